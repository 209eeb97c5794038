// `silo cg RUN_DIR`: coarse-grained fields of a run on an (r, z) grid (docs/analysis-coarse-graining.md).
// Each requested instant T becomes one frame averaging the snapshots in [T - h, T + h); with no
// instant, one frame averages the window [--t-begin, --t-end) (default: every snapshot).
// Writes HDF5 + XDMF, and prints the orifice averages of each frame as JSON for discharges.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/cg_output.hpp"
#include "analysis/orifice_averages.hpp"
#include "analysis/run_snapshots.hpp"
#include "app/commands.hpp"
#include "engine/core/memory_estimate.hpp"
#include "engine/io/run_file.hpp"

namespace silo::cli {
namespace {

struct CgArgs {
    std::string run_dir, out;
    std::vector<double> at;
    double half_width = 0.5;
    double t_begin = 0.0, t_end = std::numeric_limits<double>::infinity();
    int nr = 40, nz = 120;
    std::optional<double> z_max;  // default: the top of the highest particle in the first snapshot
    double z_max_given = 0.0;     // what --z-max said, if it was given
    double width = 0.0;  // 0: d*/2
    bool contacts = true;
    bool force = false;
    long long memory_limit_mib = 0;
    bool skip_memory_check = false;
};

// Host bytes of a grid node: the kernel's lattices and sums, the frame being averaged and its
// derived fields: twice the 1.1 KiB a node measured (peak RSS of one frame on 400 x 1000 nodes,
// 464 MB, less that of 100 x 250, 50 MB); plus one CgFields (55 doubles) a node for each frame
// kept until the file is written.
constexpr std::uint64_t kCgBytesPerNode = 2048;
constexpr std::uint64_t kCgBytesPerNodeAndFrame = 55 * sizeof(double);
// Node indices are ints in the kernel: the grid stays far below 2^31 nodes.
constexpr std::uint64_t kCgMaxNodes = 1ull << 28;

// The grid that cannot fit is refused before anything is allocated, as `silo simulate` refuses
// a run (engine/core/memory_estimate.hpp): "" when it fits.
std::string memory_problem(const CgArgs& args) {
    const std::uint64_t nodes = static_cast<std::uint64_t>(args.nr) * static_cast<std::uint64_t>(args.nz);
    if (nodes > kCgMaxNodes)
        return "--nr " + std::to_string(args.nr) + " --nz " + std::to_string(args.nz) + ": " + std::to_string(nodes) +
               " grid nodes, at most " + std::to_string(kCgMaxNodes);
    if (args.skip_memory_check) return "";
    const std::uint64_t frames = std::max<std::size_t>(1, args.at.size());
    const std::uint64_t need = nodes * (kCgBytesPerNode + frames * kCgBytesPerNodeAndFrame) + (64ull << 20);
    std::optional<std::uint64_t> have = available_memory_bytes();
    std::string source = "available (MemAvailable of /proc/meminfo)";
    if (args.memory_limit_mib > 0) {
        have = static_cast<std::uint64_t>(args.memory_limit_mib) << 20;
        source = "allowed by --memory-limit";
    }
    if (!have || need <= *have) return "";
    return "--nr " + std::to_string(args.nr) + " --nz " + std::to_string(args.nz) + ": the fields need about " +
           format_bytes(need) + ", more than the " + format_bytes(*have) + " " + source +
           " (--skip-memory-check runs it anyway)";
}

// Frames of one call: each is a whole field file's worth of data.
constexpr std::size_t kMaxInstants = 100;

// Bad options as one line naming the option; "" when all are fine. NaN passes CLI11's range
// checks (every comparison with it is false), so finiteness is checked here.
std::string option_problem(const CgArgs& args) {
    auto number = [](double v) {
        std::ostringstream s;
        s << v;
        return s.str();
    };
    if (args.at.size() > kMaxInstants)
        return "--at: " + std::to_string(args.at.size()) + " instants, at most " + std::to_string(kMaxInstants);
    for (double t : args.at)
        if (!std::isfinite(t)) return "--at " + number(t) + ": must be a finite time (s)";
    if (!std::isfinite(args.half_width))
        return "--half-width " + number(args.half_width) + ": must be a finite time (s)";
    if (!std::isfinite(args.t_begin)) return "--t-begin " + number(args.t_begin) + ": must be a finite time (s)";
    if (std::isnan(args.t_end) || args.t_end <= args.t_begin)
        return "--t-end " + number(args.t_end) + ": must be later than --t-begin " + number(args.t_begin);
    if (args.z_max && !(std::isfinite(*args.z_max) && *args.z_max > 0))
        return "--z-max " + number(*args.z_max) + ": must be a height > 0 (m)";
    if (!std::isfinite(args.width)) return "--width " + number(args.width) + ": must be finite (m)";
    return "";
}

// The output file. The default, RUN_DIR/cg_fields.h5, may be an artifact that a campaign
// recorded (with its SHA-256) when the task finished: it is replaced only with --force, else
// the fields go to the first free cg_fields-N.h5. An explicit --out that exists needs --force.
std::filesystem::path output_path(const CgArgs& args, std::string& problem) {
    namespace fs = std::filesystem;
    auto taken = [](const fs::path& file) { return fs::exists(file) || fs::exists(analysis::xdmf_path_for(file)); };
    if (!args.out.empty()) {
        if (taken(args.out) && !args.force)
            problem = "--out '" + args.out + "' exists (or its .xdmf does): pass --force to replace it";
        return args.out;
    }
    const fs::path standard = fs::path(args.run_dir) / "cg_fields.h5";
    if (args.force || !taken(standard)) return standard;
    for (int k = 1;; ++k) {
        const fs::path next = fs::path(args.run_dir) / ("cg_fields-" + std::to_string(k) + ".h5");
        if (!taken(next)) return next;
    }
}

int run_cg(const CgArgs& args) {
    namespace fs = std::filesystem;
    if (const std::string problem = option_problem(args); !problem.empty()) {
        std::cerr << "silo: " << problem << "\n";
        return 2;
    }
    if (const std::string problem = memory_problem(args); !problem.empty()) {
        std::cerr << "silo: " << problem << "\n";
        return 2;
    }
    std::string out_problem;
    const fs::path out = output_path(args, out_problem);
    if (!out_problem.empty()) {
        std::cerr << "silo: " << out_problem << "\n";
        return 2;
    }
    const fs::path h5 = fs::path(args.run_dir) / "run.h5";
    if (!fs::exists(h5)) {
        std::cerr << "silo: '" << h5.string() << "' does not exist (is RUN_DIR a run directory?)\n";
        return 2;
    }
    RunFileReader reader(h5.string());
    const nlohmann::json cfg = nlohmann::json::parse(reader.config_json());
    const ParticleAttributes particle = reader.particle();
    const std::vector<double> times = reader.snapshot_times();
    if (times.empty()) {
        std::cerr << "silo: the run has no snapshots (time.snapshot_interval was 0)\n";
        return 2;
    }
    analysis::CgOptions opt;
    opt.d_star = particle.equivalent_diameter;
    opt.width = args.width;
    opt.grid.nr = args.nr;
    opt.grid.nz = args.nz;
    opt.grid.r_max = 0.5 * cfg["silo"]["diameter"].get<double>();
    double z_top = args.z_max.value_or(0.0);
    if (!args.z_max) {
        const Snapshot first = reader.snapshot(0);
        for (const Vec3& x : first.position) z_top = std::max(z_top, x.z);
        z_top += particle.half_axis + particle.radius + 2.0 * particle.equivalent_diameter;
    }
    opt.grid.z_max = z_top;

    std::vector<std::pair<double, double>> windows;
    if (args.at.empty()) windows.push_back({args.t_begin, args.t_end});
    for (double t : args.at) windows.push_back({t - args.half_width, t + args.half_width});
    std::vector<analysis::CgFields> frames;
    nlohmann::json report = nlohmann::json::array();
    const bool discharge = cfg.value("protocol", "") == "discharge";
    analysis::CoarseGrainer grainer(opt);
    for (const auto& [t0, t1] : windows) {
        analysis::CgAverager avg(opt);
        int used = 0;
        for (std::size_t k = 0; k < times.size(); ++k) {
            if (times[k] < t0 || times[k] >= t1) continue;
            avg.add(grainer(
                analysis::to_cg_snapshot(reader.snapshot(static_cast<std::int64_t>(k)), particle, args.contacts)));
            ++used;
        }
        if (used == 0) {
            std::cerr << "silo: no snapshot in the window [" << t0 << ", " << t1 << ") s\n";
            return 2;
        }
        frames.push_back(avg.result());
        nlohmann::json j = {{"t_begin", t0}, {"t_end", t1}, {"snapshots", used}};
        if (discharge) {
            analysis::OrificeRegion region;
            region.diameter = cfg["silo"]["orifice_diameter"].get<double>();
            j["orifice"] = nlohmann::json::parse(analysis::to_json(analysis::orifice_average(frames.back(), region)));
        }
        report.push_back(j);
    }
    analysis::write_cg_fields(out, frames);
    std::cout << nlohmann::json{{"fields", out.string()},
                                {"xdmf", analysis::xdmf_path_for(out).string()},
                                {"frames", report}}.dump(2)
              << "\n";
    return 0;
}

}  // namespace

void register_cg(CLI::App& app) {
    auto a = std::make_shared<CgArgs>();
    CLI::App* sub = app.add_subcommand("cg", "Coarse-grained fields of a run on an (r, z) grid");
    sub->add_option("run_dir", a->run_dir, "Run directory (holding run.h5)")->required();
    sub->add_option("--out", a->out,
                    "Output HDF5 (default RUN_DIR/cg_fields.h5, or cg_fields-N.h5 if that exists; XDMF beside it)");
    sub->add_flag("--force", a->force, "Replace an existing output file (a campaign's recorded artifact, say)");
    sub->add_option("--at", a->at, "Instants (s): one frame each, averaging [T-h, T+h)");
    sub->add_option("--half-width", a->half_width, "h (s), default 0.5")->check(CLI::PositiveNumber);
    sub->add_option("--t-begin", a->t_begin, "Window start (s) when no --at is given");
    sub->add_option("--t-end", a->t_end, "Window end (s) when no --at is given");
    sub->add_option("--nr", a->nr, "Radial nodes (default 40)")->check(CLI::PositiveNumber);
    sub->add_option("--nz", a->nz, "Vertical nodes (default 120)")->check(CLI::PositiveNumber);
    CLI::Option* z_max = sub->add_option("--z-max", a->z_max_given, "Grid top (m); default: above the highest particle");
    sub->add_option("--width", a->width, "Kernel width w (m); default d*/2")->check(CLI::NonNegativeNumber);
    sub->add_flag("!--no-contacts", a->contacts, "Skip the contact stress (faster)");
    sub->add_option("--memory-limit", a->memory_limit_mib,
                    "Refuse grids estimated to need more than this many MiB (default: the available memory)")
        ->check(CLI::Range(1LL, 1LL << 40));
    sub->add_flag("--skip-memory-check", a->skip_memory_check, "Run even if the memory estimate exceeds the limit");
    sub->callback([a, z_max] {
        if (z_max->count() > 0) a->z_max = a->z_max_given;
        try {
            set_exit_code(run_cg(*a));
        } catch (const std::exception& e) {
            std::cerr << "silo: " << e.what() << "\n";
            set_exit_code(2);
        }
    });
}

}  // namespace silo::cli
