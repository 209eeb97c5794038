// Figures drawn from per-run files rather than from the database: colour maps of the
// coarse-grained fields (artifact kind "cg_fields", the HDF5 file of analysis/cg_output.hpp) and
// a picture of the silo with its particles (the run file run.h5, engine/io/run_file.hpp).
// Runs without those artifacts simply do not contribute; with none at all, the figures are
// listed as missing with the reason.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "reports/figures.hpp"

namespace silo::reports {

// Artifact kinds the report looks for. The run file is "run_file" as the campaign runner
// records it (campaign/run_analysis.cpp), "run_h5" accepted as well.
inline constexpr const char* kCgFieldsArtifact = "cg_fields";
inline constexpr const char* kRunFileArtifacts[] = {"run_file", "run_h5"};

// One time frame of an azimuthally averaged CG file, the fields the maps need. Arrays are
// [nz][nr] (z slowest), as in the file.
struct CgFrame {
    double time = 0.0;
    std::vector<double> phi, v_r, v_z, o_zz, s;
};
struct CgFile {
    std::vector<double> r, z;  // node positions (m)
    int frame_count = 0;
    std::vector<CgFrame> frames;  // the ones asked for
};

// Reads the grid and the frames with the given indices (negative: counted from the end;
// out-of-range indices are skipped). Throws std::runtime_error for a missing or malformed file.
CgFile read_cg_file(const std::filesystem::path& path, const std::vector<int>& frames);

// How much of the silo flows: the phi-weighted mean |V_z| near the side wall (r > 0.6 R) over
// that near the axis (r < 0.3 R), between z = R/2 and 1.5 R, in the middle frame. About 0 for
// funnel flow (stagnant zone at the wall), about 1 for mass flow.
struct MassFlowIndex {
    std::string shape;
    double orifice_mm = 0.0;
    double rotation_hz = 0.0;
    double index = 0.0;
};
double mass_flow_index(const CgFile& file, const CgFrame& frame);

struct FieldFigureResult {
    std::vector<MassFlowIndex> mass_flow;
};

// Figs. 6, 7 and the supplement's O_zz and S maps: for each (shape, D) with CG files (at most
// max_groups of them), rows of frequencies (f = 0, 0.32 Hz and the fastest where present) and
// columns of instants (first, middle, last frame). Also the mass-flow index of every CG file.
FieldFigureResult add_field_maps(const CampaignSummary& summary, FigurePlan& plan, int max_groups = 6);

// The picture of the silo: a vertical cut through the axis of one run's snapshot (the last one
// still holding at least half the particles, so that the silo is not shown empty), particles
// drawn as their silhouettes coloured by speed, walls and orifice outlined.
void add_silo_picture(const CampaignSummary& summary, FigurePlan& plan);

}  // namespace silo::reports
