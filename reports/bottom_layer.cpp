// The rods' alignment on the rotating bottom (To et al. 2021), measured from the run files.
#include <algorithm>
#include <map>

#include <nlohmann/json.hpp>

#include "analysis/bottom_alignment.hpp"
#include "analysis/run_snapshots.hpp"
#include "engine/io/run_file.hpp"
#include "reports/field_figures.hpp"

namespace silo::reports {

std::vector<BottomAngle> measure_bottom_angles(const CampaignSummary& s, int snapshots) {
    std::map<std::tuple<std::string, double, double>, const RunData*> chosen;
    for (const RunData& run : s.data.runs) {
        const ShapeInfo* shape = s.data.shape(run.shape);
        if (!shape || shape->is_sphere || !(run.rotation_hz > 0) || !run_file_artifact(run)) continue;
        const RunData*& slot = chosen[{run.shape, run.orifice_mm, run.rotation_hz}];
        if (!slot || run.seed < slot->seed) slot = &run;
    }
    std::vector<BottomAngle> out;
    for (const auto& [key, run] : chosen) {
        try {
            RunFileReader reader((s.data.directory / run_file_artifact(*run)->path).string());
            const ParticleAttributes particle = reader.particle();
            const std::vector<double> times = reader.snapshot_times();
            // The stationary window of the flow-rate measurement, else the whole run.
            const double t0 = run->result.window_begin.value_or(0.0);
            const double t1 = run->result.window_end && *run->result.window_end > t0 ? *run->result.window_end : INFINITY;
            std::vector<std::size_t> in_window;
            for (std::size_t k = 0; k < times.size(); ++k)
                if (times[k] >= t0 && times[k] <= t1) in_window.push_back(k);
            if (in_window.empty()) continue;
            analysis::BottomLayerOptions o;
            o.radius = particle.radius;
            o.half_axis = particle.half_axis;
            o.orifice_diameter = 1e-3 * run->orifice_mm;
            analysis::BottomAlignmentSums sums(o);
            const std::size_t take = std::min<std::size_t>(in_window.size(), static_cast<std::size_t>(std::max(1, snapshots)));
            for (std::size_t i = 0; i < take; ++i) {
                const std::size_t k = in_window[i * in_window.size() / take];
                sums.add(analysis::to_cg_snapshot(reader.snapshot(static_cast<std::int64_t>(k)), particle, false).particles);
            }
            const analysis::BottomAlignment b = sums.finish();
            out.push_back({run->shape, run->orifice_mm, run->rotation_hz, b.rods, b.mean_angle_deg, b.angle_stderr_deg});
        } catch (const std::exception&) {
            // An unreadable run file contributes nothing; the figures report such files.
        }
    }
    return out;
}

}  // namespace silo::reports
