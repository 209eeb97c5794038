#include "reports/field_map_grid.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "analysis/streamlines.hpp"
#include "reports/figures.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

// Tic step for the mirrored r axis: ticks at -step, 0, step (1, 2 or 5 times a power of ten, at
// most 0.8 R so that the values of neighbouring panels do not touch), three values in mm.
double radius_step(double R_mm) {
    const double limit = 0.8 * R_mm, magnitude = std::pow(10.0, std::floor(std::log10(limit)));
    double best = magnitude;
    for (double m : {1.0, 2.0, 5.0})
        if (m * magnitude <= limit * 1.0001) best = m * magnitude;
    return best;
}

// The colour scale's top: the largest value, or for the speed (whose jet below the orifice is
// an order of magnitude faster than the bulk) the 98th percentile of the nodes holding material.
double colour_top(const MapGrid& grid, const std::string& key) {
    std::vector<double> values;
    double hi = 0;
    for (const MapRow& row : grid.rows)
        for (const CgFrame& f : row.file.frames)
            for (std::size_t n = 0; n < f.phi.size(); ++n) {
                const double v = map_value(f, key, n);
                hi = std::max(hi, v);
                if (f.phi[n] > 0.1) values.push_back(v);
            }
    if (key == "speed" && values.size() > 10) {
        std::sort(values.begin(), values.end());
        hi = values[static_cast<std::size_t>(0.98 * (values.size() - 1))];
    }
    return hi > 0 ? hi : 1.0;
}

// White streamlines over the speed map: seeds along a horizontal line at 3/4 of this frame's
// column height, each traced up to the surface and down to the orifice, mirrored to the left half.
int add_streamlines(DataBlocks& data, const CgFile& file, const CgFrame& frame) {
    const analysis::PlaneField field{file.r, file.z, frame.v_r, frame.v_z, frame.phi, 0.1};
    const double R = grid_radius(file);
    double z_column = 0;
    for (std::size_t n = 0; n < frame.phi.size(); ++n)
        if (frame.phi[n] > 0.1) z_column = std::max(z_column, file.z[n / file.r.size()]);
    const auto lines =
        analysis::streamlines_from_line(field, {0.1 * R, 0.75 * z_column}, {0.9 * R, 0.75 * z_column}, 6);
    if (lines.empty()) return -1;
    const int block = data.begin("streamlines of (v_r, v_z): r (mm), z (mm); one line per paragraph, both halves");
    for (double side : {-1.0, 1.0})
        for (const analysis::Polyline& line : lines) {
            for (const analysis::Point2& p : line) data.row({side * 1e3 * p.r, 1e3 * p.z});
            data.blank_line();
        }
    return block;
}

// The tallest figure printed (cm): a page less its margins and caption.
constexpr double kMaxHeightCm = 24.0;
// The shortest panel that holds its rotated labels, "z (mm)" and "1.28 Hz" at 7 pt (cm).
constexpr double kMinPanelHeightCm = 2.0;

// The panels' common geometry: the silo radius, the top of the column shown, the layout.
struct GridGeometry {
    double R = 0.0, z_top = 0.0;
    PanelMargins margins{1.75, 0.85, 2.85, 0.6, 0.2, 0.2};
    PanelGrid layout;
    double x_step = 0.0, y_step = 0.0;
    int carrier = -1;  // the panel that carries the one colour bar
};

GridGeometry grid_geometry(const MapGrid& grid) {
    GridGeometry g;
    const CgFile& first = grid.rows.front().file;
    g.R = grid_radius(first);
    // Crop at the top of the column: the highest node with phi > 0.05 in any frame shown.
    g.z_top = first.z.front();
    for (const MapRow& row : grid.rows)
        for (const CgFrame& frame : row.file.frames)
            for (std::size_t n = 0; n < frame.phi.size(); ++n)
                if (frame.phi[n] > 0.05) g.z_top = std::max(g.z_top, row.file.z[n / row.file.r.size()]);
    g.z_top = std::min(first.z.back(), g.z_top + 0.01);

    const int nrows = static_cast<int>(grid.rows.size()), ncols = static_cast<int>(grid.column_titles.size());
    // Room: y tick values and label left, the row's f right, the instants above, the x tick
    // values, label and the horizontal colour bar with its label below.
    double width = ncols > 3 ? kDoubleColumnCm : kSingleColumnCm;
    const auto panel_width = [&] {
        return (width - g.margins.left_cm - g.margins.right_cm - (ncols - 1) * g.margins.x_spacing_cm) / ncols;
    };
    double panel_w = panel_width();
    double panel_h = panel_w * g.z_top / (2 * g.R);
    if (panel_h < kMinPanelHeightCm && width < kDoubleColumnCm) {
        // A bed flatter than wide: the rotated z label and the row's f would be longer than a
        // single column's panels are high, and overlap those of the next row.
        width = kDoubleColumnCm;
        panel_w = panel_width();
        panel_h = panel_w * g.z_top / (2 * g.R);
    }
    const double height = std::min(kMaxHeightCm, grid_height(nrows, panel_h, g.margins));
    if (grid_height(nrows, panel_h, g.margins) > kMaxHeightCm) {
        // A column too tall for the page: narrower panels and figure. Panels of the full width
        // would be shrunk by gnuplot's true aspect ratio inside their cells, and the y label, set
        // at a distance in cm from the cell, would then sit on the tick values.
        panel_h = (kMaxHeightCm - grid_height(nrows, 0.0, g.margins)) / nrows;
        panel_w = panel_h * 2 * g.R / g.z_top;
        width = ncols * panel_w + (ncols - 1) * g.margins.x_spacing_cm + g.margins.left_cm + g.margins.right_cm;
    }
    g.layout = PanelGrid{nrows, ncols, width, height, g.margins};
    g.x_step = radius_step(1e3 * g.R);
    g.y_step = nice_step(1e3 * g.z_top, 3);
    // The last panel with a frame (gnuplot draws a colour box only with a plot that uses the palette).
    for (int row = 0; row < nrows; ++row)
        for (int col = 0; col < ncols; ++col)
            if (grid.rows[row].cells[col]) g.carrier = row * ncols + col;
    return g;
}

// Mirrored r: the tick values are distances from the axis on both sides, as the paper draws them.
// Explicit tic labels ignore `set format`: the rows above the bottom one get empty ones.
std::string x_tics(double step, bool labelled) {
    const std::string a = labelled ? number_text(step) : "", zero = labelled ? "0" : "";
    return "set xtics (\"" + a + "\" " + number_text(-step) + ", \"" + zero + "\" 0, \"" + a + "\" " +
           number_text(step) + ")\n";
}

// A panel's ranges, tics, axis labels and the column's and row's titles.
std::string panel_frame(const MapGrid& grid, const GridGeometry& geometry, int row, int col, double lo, double hi) {
    const int nrows = geometry.layout.rows, ncols = geometry.layout.columns;
    std::string body = panel_reset();
    body += "set size ratio -1\nset xrange [" + number_text(-1e3 * geometry.R) + ":" + number_text(1e3 * geometry.R) +
            "]\n";
    body += "set yrange [0:" + number_text(1e3 * geometry.z_top) + "]\nset cbrange [" + number_text(lo) + ":" +
            number_text(hi) + "]\n";
    body += "set tics font \",6\" front\n" + x_tics(geometry.x_step, row == nrows - 1) + "set ytics 0, " +
            number_text(geometry.y_step) + ", " +
            // no value at the very top: it would touch the 0 of the panel above
            number_text(1e3 * geometry.z_top - 0.3 * geometry.y_step) + "\n";
    body += row == nrows - 1 ? geometry.layout.xlabel("{/:Italic r} (mm)") : "set format x ''\n";
    body += col == 0 ? geometry.layout.ylabel("{/:Italic z} (mm)") : "set format y ''\n";
    if (row == 0)
        body += "set label 5 " + gnuplot_quote(grid.column_titles[col]) +
                " at graph 0.5, graph 1 center offset 0, 0.7 font \",7\"\n";
    if (col == ncols - 1)
        body += "set label 6 " + gnuplot_quote(number_text(grid.rows[row].rotation_hz) + " Hz") +
                " at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font \",7\"\n";
    return body;
}

// One horizontal colour bar under the whole grid.
std::string colour_bar(const GridGeometry& grid, const std::string& label, double lo, double hi) {
    const double width = grid.layout.width_cm, height = grid.layout.height_cm;
    const double x0 = grid.margins.left_cm / width, w = 1 - (grid.margins.left_cm + grid.margins.right_cm) / width;
    return "set colorbox horizontal user origin screen " + number_text(x0 + 0.15 * w) + ", screen " +
           number_text(1.25 / height) + " size screen " + number_text(0.7 * w) + ", screen " +
           number_text(0.22 / height) + "\nset cblabel " + gnuplot_quote(label) +
           " font \",7\" offset 0, 0.4\nset cbtics font \",6\" scale 0.5\n" + "set cbtics " +
           number_text(nice_step(hi - lo, 4)) + "\n";
}

// The map of one frame as an image (each row of nodes one scan line, mirrored -r ... r) with,
// for the speed, its streamlines: the panel's plot command.
std::string plot_frame(DataBlocks& data, const MapGrid& grid, const MapRow& row, const CgFrame& frame, double z_top,
                       const std::string& key) {
    const CgFile& file = row.file;
    const int block =
        data.begin(grid.block_title + ", f = " + number_text(row.rotation_hz) + " Hz, t = " + number_text(frame.time) +
                   " s (" + frame.source + "): r (mm), z (mm), " + key);
    const std::size_t nr = file.r.size();
    for (std::size_t iz = 0; iz < file.z.size() && file.z[iz] <= z_top; ++iz) {
        for (std::size_t k = nr; k-- > 0;)
            data.row({-1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, key, iz * nr + k)});
        for (std::size_t k = 0; k < nr; ++k)
            data.row({1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, key, iz * nr + k)});
        data.blank_line();
    }
    std::string plot = "plot data index " + std::to_string(block) + " using 1:2:3 with image notitle";
    if (key == "speed") {
        const int lines = add_streamlines(data, file, frame);
        if (lines >= 0)
            plot += ", data index " + std::to_string(lines) + " using 1:2 with lines lc rgb '#ffffff' lw 0.6 notitle";
    }
    return plot + "\n";
}

}  // namespace

MapRunGroups lowest_seed_runs(const CampaignData& data, const std::function<bool(const RunData&)>& usable) {
    MapRunGroups groups;
    for (const RunData& run : data.runs) {
        if (!usable(run)) continue;
        std::size_t k = 0;
        while (k < data.shapes.size() && data.shapes[k].label != run.point.shape) ++k;
        const RunData*& slot = groups[{k, run.point.orifice_mm}][run.point.rotation_hz];
        if (!slot || run.point.seed < slot->point.seed) slot = &run;
    }
    return groups;
}

namespace {

// The paper's maps: L/d = 3.3 at D = 54 mm in the main text and Fig. S1, L/d = 2.5 and 4.0 at
// D = 60 mm in Figs. S2 and S3 (the supplement moved them to 60 mm: one of them clogs at 54 mm).
struct PaperMaps {
    double aspect_ratio, orifice_mm;
    const char *phi, *speed, *o_zz, *s;
};
constexpr PaperMaps kPaperMaps[] = {
    {3.3, 54.0, "Fig. 6", "Fig. 7", "Fig. S1a", "Fig. S1b"},
    {2.5, 60.0, "Fig. S2a", "Fig. S2b", "", ""},
    {4.0, 60.0, "Fig. S3a", "Fig. S3b", "", ""},
};

// The shapes' L/d as campaigns write them (3.3, 2.5) and the report reads them back.
bool same_case(const ShapeInfo& shape, double orifice_mm, const PaperMaps& maps) {
    return !shape.is_sphere && std::abs(shape.aspect_ratio - maps.aspect_ratio) < 0.05 &&
           std::abs(orifice_mm - maps.orifice_mm) < 0.5;
}

const char* figure_of(const PaperMaps& maps, const std::string& quantity) {
    if (quantity == "phi") return maps.phi;
    if (quantity == "speed") return maps.speed;
    if (quantity == "o_zz") return maps.o_zz;
    return quantity == "s" ? maps.s : "";
}

}  // namespace

std::vector<MapGroupKey> drawing_order(const MapRunGroups& groups, const std::vector<ShapeInfo>& shapes) {
    const auto rank = [&](const MapGroupKey& key) {
        const ShapeInfo& shape = shapes.at(key.first);
        for (std::size_t k = 0; k < std::size(kPaperMaps); ++k)
            if (same_case(shape, key.second, kPaperMaps[k])) return static_cast<int>(k);
        if (std::abs(key.second - 60.0) < 0.5) return 10;
        return shape.is_sphere ? 30 : 20;
    };
    std::vector<MapGroupKey> order;
    for (const auto& group : groups) order.push_back(group.first);
    std::stable_sort(order.begin(), order.end(), [&](const MapGroupKey& a, const MapGroupKey& b) {
        const int ra = rank(a), rb = rank(b);
        if (ra != rb) return ra < rb;
        const ShapeInfo &sa = shapes.at(a.first), &sb = shapes.at(b.first);
        if (sa.is_sphere != sb.is_sphere) return !sa.is_sphere;  // rods first
        if (sa.aspect_ratio != sb.aspect_ratio) return sa.aspect_ratio < sb.aspect_ratio;
        return a < b;
    });
    return order;
}

std::string paper_map_figure(const ShapeInfo& shape, double orifice_mm, const std::string& quantity) {
    for (const PaperMaps& maps : kPaperMaps)
        if (same_case(shape, orifice_mm, maps)) return figure_of(maps, quantity);
    return "";
}

std::string paper_map_kind(const std::string& quantity) { return figure_of(kPaperMaps[0], quantity); }

std::vector<double> row_frequencies(const std::map<double, const RunData*>& by_f) {
    std::vector<double> wanted;
    const auto absent = [&](double f) { return std::find(wanted.begin(), wanted.end(), f) == wanted.end(); };
    for (double want : {0.0, 0.32, by_f.rbegin()->first})
        if (by_f.count(want) && absent(want)) wanted.push_back(want);
    for (const auto& [f, run] : by_f)
        if (wanted.size() < 3 && absent(f)) wanted.push_back(f);
    std::sort(wanted.begin(), wanted.end());
    return wanted;
}

double map_value(const CgFrame& frame, const std::string& key, std::size_t node) {
    if (key == "phi") return frame.phi[node];
    if (key == "speed") return std::hypot(frame.v_r[node], frame.v_z[node]);
    if (key == "o_zz") return frame.o_zz[node];
    return frame.s[node];
}

MapGridDrawing draw_map_grid(const MapGrid& grid, const std::string& key, const std::string& colour_label) {
    const GridGeometry g = grid_geometry(grid);
    MapGridDrawing out;
    out.width_cm = g.layout.width_cm;
    out.height_cm = g.layout.height_cm;
    out.lo = key == "s" ? 1.0 / 3.0 : 0.0;
    out.hi = key == "o_zz" || key == "s" ? 1.0 : colour_top(grid, key);
    DataBlocks data;
    std::string body = g.layout.layout();
    const int ncols = g.layout.columns;
    for (int row = 0; row < g.layout.rows; ++row)
        for (int col = 0; col < ncols; ++col) {
            body += panel_frame(grid, g, row, col, out.lo, out.hi);
            body += row * ncols + col == g.carrier ? colour_bar(g, colour_label, out.lo, out.hi) : "unset colorbox\n";
            const MapRow& r = grid.rows[row];
            if (!r.cells[col]) {
                out.some_missing = true;
                body += "set label 2 'no data' at graph 0.5, graph 0.5 center font \",6\"\nplot NaN notitle\n";
                continue;
            }
            body += plot_frame(data, grid, r, r.file.frames[*r.cells[col]], g.z_top, key);
        }
    body += "unset multiplot\n";
    out.data = data.str();
    out.body = body;
    return out;
}

}  // namespace silo::reports
