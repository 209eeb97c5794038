// Figures drawn from per-run files rather than from the database: colour maps of the
// coarse-grained fields (artifact kind "cg_fields", the HDF5 file of analysis/cg_output.hpp, or
// the run file itself, coarse grained at the instants asked for) and a picture of the silo with
// its particles (the run file run.h5, engine/io/run_file.hpp). Runs without those artifacts
// simply do not contribute; with none at all, the figures are listed as missing with the reason.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "reports/field_frames.hpp"
#include "reports/figures.hpp"

namespace silo::reports {

// Artifact kinds the report looks for. The run file is "run_file" as the campaign runner
// records it (campaign/run_analysis.cpp), "run_h5" accepted as well.
inline constexpr const char* kCgFieldsArtifact = "cg_fields";
inline constexpr const char* kRunFileArtifacts[] = {"run_file", "run_h5"};

// The run file of a run, if it recorded one.
const db::Artifact* run_file_artifact(const RunData& run);

struct FieldMapOptions {
    // Instants (s since the discharge started) of the map columns, as the paper's "t = 0.5, 2,
    // 4 s"; empty: the frames of the CG files (the instants the campaign chose).
    std::vector<double> times;
    double half_width = 0.5;  // each instant averages [t - h, t + h): the paper's 1 s windows
    int max_groups = 6;       // (shape, D) groups drawn
};

// Measurements on the maps' frames (the middle instant shown), for the claims.
struct MassFlowIndex {
    CampaignPoint point;  // of the run drawn (lowest seed)
    double index = 0.0;  // mass_flow_index
};
struct SurfaceShape {
    CampaignPoint point;  // of the run drawn (lowest seed)
    double depression_over_r = 0.0;  // TopSurface::depression / silo radius
};

// The in-plane angle of the rods on the rotating bottom to its motion (analysis/bottom_alignment.hpp).
struct BottomAngle {
    CampaignPoint point;  // of the run measured (lowest seed)
    int rods = 0;
    double mean_deg = 0.0, stderr_deg = 0.0;
};

// What the claims take from the per-run files.
struct FieldFigureResult {
    std::vector<MassFlowIndex> mass_flow;
    std::vector<SurfaceShape> surfaces;
    std::vector<BottomAngle> bottom_angles;
};

// The bottom layer's angle of every rotating rod run with a run file (lowest seed of each
// (shape, D, f)), over up to `snapshots` snapshots of its stationary window.
std::vector<BottomAngle> measure_bottom_angles(const CampaignSummary& summary, int snapshots = 20);

// Figs. 6, 7 and the supplement's O_zz and S maps (Fig. S1): for each (shape, D) with CG files
// or run files (at most max_groups of them), rows of frequencies (f = 0, 0.32 Hz and the fastest
// where present) and columns of instants. Fig. 7 carries the streamlines of (v_r, v_z)
// (analysis/streamlines.hpp) in white.
FieldFigureResult add_field_maps(const CampaignSummary& summary, FigurePlan& plan, const FieldMapOptions& options = {});

// The picture of the silo (paper Fig. 1): a vertical cut through the axis of one run's snapshot,
// the spherocylinders drawn as their silhouettes (the stadium the capsule projects to), coloured by
// speed where the grains flow, else by the tilt of their axes; walls, the rotating bottom and
// the orifice marked. The run: `run_file` if given, else the campaign's run closest to
// L/d = 3.3 under rotation. The snapshot: the one nearest the first of `times` that the run
// holds, else the last that still holds half of the particles (a discharge ends empty).
void add_silo_picture(const CampaignSummary& summary, FigurePlan& plan,
                      const std::optional<std::filesystem::path>& run_file = {}, const std::vector<double>& times = {});

}  // namespace silo::reports
