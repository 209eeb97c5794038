// A grid of (r, z) colour maps of one quantity: a row per run (one rotation frequency each), a
// column per instant, mirrored about the axis at true aspect ratio, one colour scale. The drawing
// that the field-map figures share: those from CG files and run files (field_figures.cpp) and
// those from field bins (field_bin_figures.cpp).
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "reports/campaign_data.hpp"
#include "reports/field_frames.hpp"

namespace silo::reports {

// The runs a grid of maps can draw: by (shape index in CampaignData::shapes, D) and then f, the
// run of the lowest seed among those `usable` accepts.
using MapRunGroups = std::map<std::pair<std::size_t, double>, std::map<double, const RunData*>>;
MapRunGroups lowest_seed_runs(const CampaignData& data, const std::function<bool(const RunData&)>& usable);

// The order in which the report draws the groups (at most FieldMapOptions::max_groups of them):
// the paper's own maps first, L/d = 3.3 at D = 54 mm (Figs. 6, 7, S1), then L/d = 2.5 and 4.0 at
// D = 60 mm (Figs. S2, S3); then the other groups at D = 60 mm, the orifice of Figs. 8-10, so that
// the spheres' maps stand beside the rods'; then the rest, rods before spheres, by L/d and D.
// A campaign's first groups in key order are its spheres, which the paper maps nowhere.
using MapGroupKey = MapRunGroups::key_type;
std::vector<MapGroupKey> drawing_order(const MapRunGroups& groups, const std::vector<ShapeInfo>& shapes);

// The paper's figure of a group's map of `quantity` ("phi", "speed", "o_zz", "s"): "Fig. 6",
// "Fig. S2a", ...; empty where the paper draws no such map of that (shape, D).
std::string paper_map_figure(const ShapeInfo& shape, double orifice_mm, const std::string& quantity);

// The paper's main figure of that kind of map (L/d = 3.3 at D = 54 mm: "Fig. 6" for "phi"), which
// a (shape, D) the paper does not map is drawn as.
std::string paper_map_kind(const std::string& quantity);

// The rows of a group: f = 0, the paper's 0.32 Hz and the fastest, where present; else the first
// three; in increasing order.
std::vector<double> row_frequencies(const std::map<double, const RunData*>& by_f);

// One row: a run's grid with its frames, and which frame each column shows (none: the panel
// says "no data").
struct MapRow {
    double rotation_hz = 0.0;
    CgFile file;
    std::vector<std::optional<std::size_t>> cells;  // per column, an index into file.frames
};

struct MapGrid {
    std::vector<MapRow> rows;                // all on one grid of nodes
    std::vector<std::string> column_titles;  // gnuplot text above the top row, e.g. "{/:Italic t} = 2 s"
    std::string block_title;                 // the data blocks' names begin with it, e.g. "sphere, D = 60 mm"
};

// A quantity a figure of maps shows, with the figure's name prefix and title.
struct MapQuantity {
    const char* key;     // as map_value takes it
    const char* figure;  // name prefix
    const char* title;
    const char* label;  // colour bar label, with the unit
};

// The value a map shows at a node: "phi", "speed" (in-plane |(v_r, v_z)|), "o_zz" or "s".
double map_value(const CgFrame& frame, const std::string& key, std::size_t node);

// What one quantity's figure of the grid needs: its data blocks and gnuplot commands, its size
// and the colour range shown.
struct MapGridDrawing {
    std::string data, body;
    double width_cm = 0.0, height_cm = 0.0;
    double lo = 0.0, hi = 1.0;
    bool some_missing = false;  // some panel says "no data"
};

// The grid's panels for `key` (as map_value), with `colour_label` under the one colour bar. The
// speed maps carry the streamlines of (v_r, v_z) in white.
MapGridDrawing draw_map_grid(const MapGrid& grid, const std::string& key, const std::string& colour_label);

}  // namespace silo::reports
