// The rods' alignment on the rotating bottom (To et al. 2021): as measured where each run finished
// (stored with its result), else from its run file.
#include <algorithm>
#include <map>

#include <nlohmann/json.hpp>

#include <cmath>

#include "analysis/bottom_alignment.hpp"
#include "engine/io/run_file.hpp"
#include "reports/field_figures.hpp"

namespace silo::reports {

std::vector<BottomAngle> measure_bottom_angles(const CampaignSummary& summary, int snapshots) {
    std::map<CampaignPoint, const RunData*> chosen;  // the lowest seed of each point
    for (const RunData& run : summary.data.runs) {
        const ShapeInfo* shape = summary.data.shape(run.point.shape);
        const bool stored = run.result.json.contains("bottom_alignment");
        if (!shape || shape->is_sphere || !(run.point.rotation_hz > 0) || !(stored || run_file_artifact(run))) continue;
        const RunData*& slot = chosen[run.point.over_seeds()];
        if (!slot || run.point.seed < slot->point.seed) slot = &run;
    }
    std::vector<BottomAngle> out;
    for (const auto& [key, run] : chosen) {
        if (const auto& j = run->result.json; j.contains("bottom_alignment")) {
            const auto& b = j["bottom_alignment"];
            out.push_back({run->point, b.value("rods", 0), b.value("mean_angle_deg", 0.0), b.value("angle_stderr_deg", 0.0)});
            continue;
        }
        if (!run_file_artifact(*run)) continue;
        try {
            RunFileReader reader((summary.data.directory / run_file_artifact(*run)->path).string());
            // The stationary window of the flow-rate measurement, else the whole run.
            const double t0 = run->result.window_begin.value_or(0.0);
            const double t1 = run->result.window_end && *run->result.window_end > t0 ? *run->result.window_end : INFINITY;
            const analysis::BottomAlignment b =
                analysis::measure_bottom_alignment(reader, 1e-3 * run->point.orifice_mm, t0, t1, snapshots);
            out.push_back({run->point, b.rods, b.mean_angle_deg, b.angle_stderr_deg});
        } catch (const std::exception&) {
            // An unreadable run file contributes nothing; the figures report such files.
        }
    }
    return out;
}

}  // namespace silo::reports
