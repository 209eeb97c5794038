#include "validation/discharge_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/run/run_driver.hpp"
#include "validation/state_compare.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace silo::validation {
namespace {

// dt 1e-5 s: a tenth of the rods' contact time, as the small test configs use. The pile is
// dropped with e_n = 0.3, so that it comes nearly to rest within a few tenths of a second (a
// start with contacts everywhere, a bed about 3 cm deep); the discharge has the paper's e_n.
json fill_json(int count) {
    return {{"name", "selftest-pile"},
            {"protocol", "fill"},
            {"seed", 7},
            {"particles", {{"shape", "spherocylinder"}, {"aspect_ratio", 3.3}, {"count", count}}},
            {"silo", {{"diameter", 0.08}}},
            {"contact", {{"restitution", 0.3}}},
            {"time", {{"dt", 1e-5}, {"max_time", 1.0}, {"snapshot_interval", 0.0}}}};
}

struct FileDifference {
    std::int64_t exits = 0, timeseries = 0, snapshots = 0;
};

FileDifference compare_run_files(const std::string& a_path, const std::string& b_path) {
    RunFileReader a(a_path), b(b_path);
    FileDifference d;
    const auto ea = a.exits(), eb = b.exits();
    d.exits = static_cast<std::int64_t>(std::max(ea.size(), eb.size()) - std::min(ea.size(), eb.size()));
    for (std::size_t k = 0; k < std::min(ea.size(), eb.size()); ++k)
        d.exits += ea[k].particle != eb[k].particle || std::memcmp(&ea[k].time, &eb[k].time, sizeof(double)) != 0 ||
                   std::memcmp(&ea[k].mass, &eb[k].mass, sizeof(double)) != 0 ||
                   std::memcmp(&ea[k].velocity, &eb[k].velocity, sizeof(Vec3)) != 0;
    const auto cols = a.timeseries_columns();
    d.timeseries += cols != b.timeseries_columns();
    for (const auto& c : cols) d.timeseries += differing_values(a.timeseries(c), b.timeseries(c));
    const std::int64_t n = std::min(a.snapshot_count(), b.snapshot_count());
    d.snapshots = std::max(a.snapshot_count(), b.snapshot_count()) - n;
    for (std::int64_t k = 0; k < n; ++k) {
        const Snapshot sa = a.snapshot(k), sb = b.snapshot(k);
        d.snapshots += (sa.step != sb.step) + differing_values(sa.id, sb.id) +
                       differing_values(sa.position, sb.position) + differing_values(sa.velocity, sb.velocity) +
                       differing_values(sa.axis, sb.axis) + differing_values(sa.angular_velocity, sb.angular_velocity) +
                       differing_values(sa.contacts, sb.contacts);
    }
    return d;
}

RunSummary run(const RunConfig& config, Backend& backend, const std::string& dir, bool resume,
               std::int64_t halt, std::int64_t every) {
    RunOptions opt;
    opt.out_dir = dir;
    opt.resume = resume;
    opt.halt_after_steps = halt;
    opt.checkpoint_every_steps = every;
    opt.backend_label = backend.name();
    opt.threads = 1;
    return run_protocol(config, backend, opt);
}

}  // namespace

ShortDischarge make_short_discharge(const std::string& work_dir, int count, double settle_seconds,
                                    double seconds) {
    const json fj = fill_json(count);
    const RunConfig fill = parse_run_config(fj);
    SimState pile = make_fill_gas(fill);
    {
        auto cpu = make_cpu_backend(1);
        cpu->upload(pile);
        cpu->advance(static_cast<std::int64_t>(settle_seconds / fill.time.dt + 0.5));
        cpu->download(pile);
    }
    const std::string pile_path = (fs::path(work_dir) / "pile.ckpt").string();
    write_checkpoint(pile_path, pile, DriverProgress{}, to_json(fill).dump());

    json dj = fj;
    dj.erase("contact");
    dj["name"] = "selftest-discharge";
    dj["protocol"] = "discharge";
    dj["silo"]["orifice_diameter"] = 0.04;
    dj["silo"]["rotation_hz"] = 1.0;
    dj["time"]["max_time"] = seconds;
    dj["time"]["snapshot_interval"] = 0.02;
    dj["discharge"] = {{"initial_state", pile_path}, {"clog_time", 0.5}};
    ShortDischarge out;
    out.config = parse_run_config(dj);
    out.start = make_discharge_start(out.config);
    return out;
}

Rows backends_agree(const std::string& label, Backend& a, Backend& b, const SimState& start,
                    int chunks, std::int64_t steps, bool lists, const StateTamper& tamper_b) {
    SimState start_b = start;
    if (tamper_b) tamper_b(start_b);
    a.upload(start);
    b.upload(start_b);
    std::int64_t worst = 0, fewest_contacts = -1;
    StateDifference last;
    SimState sa, sb;
    for (int c = 0; c < chunks; ++c) {
        a.advance(steps);
        b.advance(steps);
        a.download(sa);
        b.download(sb);
        last = compare_states(sa, sb, lists);
        worst = std::max(worst, last.values);
        const std::int64_t contacts = a.diagnostics().pair_contacts;
        fewest_contacts = fewest_contacts < 0 ? contacts : std::min(fewest_contacts, contacts);
    }
    std::int64_t exits = 0;
    for (std::int64_t e : sa.exit_step) exits += e >= 0;
    const std::string what = label + ", " + std::to_string(chunks * steps) + " steps";
    Rows rows = {at_most(what + ": values differing", 0.0, static_cast<double>(worst), 0.0),
                 above(what + ": exits (the orifice acts)", std::nan(""), static_cast<double>(exits), 0.0),
                 // A bed, not a gas (a dropped gas has a few contacts in all): a settled bed of
                 // these rods has about 2 a particle, the discharge (orifice open, bottom
                 // turning) loosens it to about 0.5-1.
                 above(what + ": fewest pair contacts / particle", std::nan(""),
                       static_cast<double>(fewest_contacts) / start.size(), 0.25)};
    rows[0].note = describe(last);
    return rows;
}

Rows resume_equals_uninterrupted(const BackendFactory& make_backend, const RunConfig& config,
                                 const std::string& work_dir, std::int64_t halt, std::int64_t every,
                                 const StateTamper& tamper_checkpoint) {
    const std::string straight = (fs::path(work_dir) / "straight").string();
    const std::string halted = (fs::path(work_dir) / "halted").string();
    const RunSummary ref = run(config, *make_backend(), straight, false, 0, 0);
    const RunSummary first = run(config, *make_backend(), halted, false, halt, every);
    const RunSummary second = run(config, *make_backend(), halted, true, halt, every);
    // As if killed after writing more of run.h5 than the newest checkpoint covers: drop it.
    std::vector<fs::path> ckpts;
    for (const auto& e : fs::directory_iterator(fs::path(halted) / "checkpoints"))
        if (e.path().extension() == ".ckpt") ckpts.push_back(e.path());
    std::sort(ckpts.begin(), ckpts.end());
    if (ckpts.size() < 2) throw std::runtime_error("resume check: the halted run kept fewer than two checkpoints");
    fs::remove(ckpts.back());
    if (tamper_checkpoint) {
        SimState state;
        DriverProgress d;
        std::string cfg;
        read_checkpoint(ckpts.front().string(), state, d, cfg);
        tamper_checkpoint(state);
        write_checkpoint(ckpts.front().string(), state, d, cfg);
    }
    const RunSummary fin = run(config, *make_backend(), halted, true, 0, 0);

    const StateDifference state =
        compare_states(read_checkpoint_state(straight + "/final_state.ckpt"),
                       read_checkpoint_state(halted + "/final_state.ckpt"), true);
    const FileDifference file = compare_run_files(straight + "/run.h5", halted + "/run.h5");
    const std::string what = "resume = uninterrupted";
    Rows rows = {
        absolute(what + ": first session halted at step", static_cast<double>(halt), static_cast<double>(first.steps), 0.0),
        absolute(what + ": second session halted at step", static_cast<double>(2 * halt), static_cast<double>(second.steps), 0.0),
        absolute(what + ": steps", static_cast<double>(ref.steps), static_cast<double>(fin.steps), 0.0),
        above(what + ": exits (the orifice acts)", std::nan(""), static_cast<double>(ref.exits), 0.0),
        at_most(what + ": final state values differing", 0.0, static_cast<double>(state.values), 0.0),
        at_most(what + ": run.h5 exit records differing", 0.0, static_cast<double>(file.exits), 0.0),
        at_most(what + ": run.h5 time-series values differing", 0.0, static_cast<double>(file.timeseries), 0.0),
        at_most(what + ": run.h5 snapshot values differing", 0.0, static_cast<double>(file.snapshots), 0.0),
    };
    rows[4].note = describe(state);
    return rows;
}

}  // namespace silo::validation
