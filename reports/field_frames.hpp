// The coarse-grained (r, z) frames the field maps show, at the instants asked for: each instant
// is the field averaged over [t - h, t + h) (the paper's 1 s windows, h = 0.5 s). A frame comes
// from the run's CG file (analysis/cg_output.hpp) when it holds one centred on the instant, else
// it is coarse grained here from the run file's snapshots in that window. Also the measurements
// the claims take from the maps: the mass-flow index and the top surface.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace silo::analysis {
struct CgFields;
}

namespace silo::reports {

// One time frame, the fields the maps need. Arrays are [nz][nr] (z slowest), as in the file.
struct CgFrame {
    double time = 0.0;         // the instant (s since the discharge started)
    std::string source;        // "CG file" or "run file"
    std::vector<double> phi, v_r, v_z, o_zz, s;
};
struct CgFile {
    std::vector<double> r, z;  // node positions (m)
    int frame_count = 0;       // frames in the file
    std::vector<CgFrame> frames;
};

// The map fields of coarse-grained fields (the derived ones: finalize_fields has run), as a frame
// of the instant `time`; `source` says where they came from, for the figures' data blocks.
CgFrame frame_of(const analysis::CgFields& fields, double time, std::string source);

// Reads the grid and the frames with the given indices (negative: counted from the end;
// out-of-range indices are skipped); an empty list reads every frame. Throws
// std::runtime_error for a missing or malformed file.
CgFile read_cg_file(const std::filesystem::path& path, const std::vector<int>& frames);

// Where a run's frames can come from; either may be missing.
struct FrameSources {
    std::optional<std::filesystem::path> cg_file, run_file;
};

// The frames at the instants (seconds since the discharge started), averaged over
// [t - half_width, t + half_width). With no instants, every frame of the CG file. An instant
// that neither source can give (the run ended before it) is left out: the result's frames are
// those found, in the order asked. Throws std::runtime_error when a file is unreadable or has no
// grid at all.
CgFile frames_at(const FrameSources& sources, const std::vector<double>& times, double half_width);

// How much of the silo flows: the phi-weighted mean |V_z| near the side wall (r > 0.6 R) over
// that near the axis (r < 0.3 R), between z = R/2 and 1.5 R. About 0 for funnel flow (stagnant
// zone at the wall), about 1 for mass flow.
double mass_flow_index(const CgFile& file, const CgFrame& frame);

// The top surface: at each node column, the height where phi falls through `threshold` coming
// down from the top (linear between nodes). depression = mean height at 0.6 R < r < 0.9 R minus
// mean height at r < 0.3 R: positive for the central dip of funnel flow, about 0 for a flat top.
struct TopSurface {
    bool found = false;
    double depression = 0.0;  // m
    std::vector<double> height;  // per node column (NaN where the column holds no material)
};
TopSurface top_surface(const CgFile& file, const CgFrame& frame, double threshold = 0.25);

// The silo radius the grid covers (the last node plus half a cell).
double grid_radius(const CgFile& file);

}  // namespace silo::reports
