#include "engine/run/run_outputs.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "analysis/cg_output.hpp"
#include "engine/run/run_driver.hpp"

namespace silo {
namespace fs = std::filesystem;
using nlohmann::json;

json RunSummary::to_json() const {
    json j = {{"status", status},
              {"stop_reason", stop_reason},
              {"exits", exits},
              {"remaining", remaining},
              {"simulated_time", simulated_time},
              {"steps", steps},
              {"wall_seconds", wall_seconds},
              {"particle_steps_per_second", particle_steps_per_second}};
    if (column_height > 0) {
        j["column_height"] = column_height;
        j["packing_fraction"] = packing_fraction;
    }
    return j;
}

const std::vector<std::string>& time_series_columns() {
    static const std::vector<std::string> columns = {"time",          "kinetic_translational",
                                           "kinetic_rotational", "active",
                                           "exited",        "pair_contacts",
                                           "max_overlap_ratio", "rebuilds"};
    return columns;
}

std::optional<fs::path> newest_checkpoint(const fs::path& dir) {
    std::optional<fs::path> best;
    std::int64_t best_step = -1;
    if (!fs::exists(dir)) return best;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("ckpt_", 0) != 0 || e.path().extension() != ".ckpt") continue;
        // Only the names it writes (ckpt_<digits>.ckpt): another file is not a checkpoint.
        const std::string digits = n.substr(5, n.size() - 10);
        if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
        const std::int64_t step = std::stoll(digits);
        if (step > best_step) {
            best_step = step;
            best = e.path();
        }
    }
    return best;
}

void write_run_checkpoint(const fs::path& run_dir, const SimState& state, const DriverProgress& progress,
                          const std::string& config_text, const std::string& analysis_state) {
    const fs::path cdir = checkpoint_dir(run_dir);
    fs::create_directories(cdir);
    char name[64];
    std::snprintf(name, sizeof name, "ckpt_%012lld.ckpt", static_cast<long long>(state.step));
    // HDF5 is not crash-safe: a kill between checkpoints can leave run.h5 unreadable. A copy of
    // the flushed file taken with each checkpoint is what a resume starts from.
    const fs::path copy = cdir / (std::string(name, std::strlen(name) - 5) + ".h5");
    fs::copy_file(run_dir / "run.h5", copy.string() + ".tmp", fs::copy_options::overwrite_existing);
    fs::rename(copy.string() + ".tmp", copy);
    write_checkpoint((cdir / name).string(), state, progress, config_text, analysis_state);
    // Keep the two newest (with their run-file copies).
    std::vector<fs::path> all;
    for (const auto& e : fs::directory_iterator(cdir))
        if (e.path().extension() == ".ckpt") all.push_back(e.path());
    std::sort(all.begin(), all.end());
    for (std::size_t m = 0; m + 2 < all.size(); ++m) {
        fs::remove(all[m]);
        fs::remove(fs::path(all[m]).replace_extension(".h5"));
    }
}

// analysis.h5, the field maps (cg_fields.h5 + .xdmf, where the reports look) and the field
// bins (field_bins.h5).
void write_analysis_outputs(const fs::path& run_dir, const analysis::InRunAnalysis& analysis) {
    analysis.write_outputs(run_dir);
}

ParticleAttributes attributes_of(const ShapeProperties& sp) {
    return ParticleAttributes{sp.radius, sp.half_axis, sp.volume, sp.mass, sp.equivalent_diameter};
}

analysis::InRunOptions in_run_options(const RunConfig& c, const ShapeProperties& sp) {
    analysis::InRunOptions o;
    o.interval = c.analysis.interval;
    o.d_star = sp.equivalent_diameter;
    o.region = {c.silo.orifice_diameter, c.analysis.orifice_height};
    o.aeff.orifice_diameter = c.silo.orifice_diameter;
    o.aeff.z_over_d_min = 0.0;
    o.aeff.z_over_d_max = c.analysis.aeff_z_over_d_max;
    o.aeff.bins = c.analysis.aeff_bins;
    o.fields.times = c.analysis.field_times;
    o.fields.half_width = c.analysis.field_half_width;
    o.fields.nr = c.analysis.field_nr;
    o.fields.nz = c.analysis.field_nz;
    o.fields.bin_width = c.analysis.field_bin_width;
    o.fields.max_bins = c.analysis.field_max_bins;
    o.fields.frames = c.analysis.field_frames;
    o.fields.silo_diameter = c.silo.diameter;
    o.radius = sp.radius;
    o.half_axis = sp.half_axis;
    return o;
}

}  // namespace silo
