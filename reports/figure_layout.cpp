// The pieces every figure is built of (figures.hpp): number texts, the panel grid and its
// labels, axes and keys, and the captions' words for shapes and error bars.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "reports/figures.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

std::string join_clauses(const std::vector<std::string>& clauses) {
    std::string s;
    for (std::size_t i = 0; i < clauses.size(); ++i) s += (i ? ", \\\n     " : "") + clauses[i];
    return s;
}

}  // namespace

int panel_grid_columns(std::size_t panels) { return panels <= 1 ? 1 : 2; }

int panel_grid_rows(std::size_t panels) {
    return std::max(1, static_cast<int>((panels + panel_grid_columns(panels) - 1) / panel_grid_columns(panels)));
}

std::vector<const ExperimentPoint*> experiment_of_shape(const CampaignSummary& summary, const std::string& shape) {
    std::vector<const ExperimentPoint*> out;
    for (const ExperimentPoint& e : summary.experiment)
        if (const ShapeInfo* m = match_experiment_shape(summary.data, e.point.shape); m && m->label == shape)
            out.push_back(&e);
    return out;
}

std::string shape_notation(const CampaignSummary& summary, const ShapeInfo& shape) {
    std::string text = shape.is_sphere ? "spheres" : "L/d = " + number_text(shape.aspect_ratio);
    // Two shapes of one L/d (rods of other diameters, say) keep their labels apart.
    const auto same =
        std::count_if(summary.data.shapes.begin(), summary.data.shapes.end(), [&](const ShapeInfo& other) {
            return other.is_sphere == shape.is_sphere &&
                   (shape.is_sphere || number_text(other.aspect_ratio) == number_text(shape.aspect_ratio));
        });
    return same > 1 ? text + " (" + shape.label + ")" : text;
}

std::string shape_notation(const CampaignSummary& summary, const std::string& label) {
    const ShapeInfo* shape = summary.data.shape(label);
    return shape ? shape_notation(summary, *shape) : label;
}

std::string error_kind_text(const std::vector<SeedMean>& values) {
    int single = 0, over_seeds = 0, none = 0;
    std::set<int> seeds;
    for (const SeedMean& mean : values) {
        if (!mean.valid()) continue;
        if (!mean.error)
            ++none;
        else if (mean.single_run_error)
            ++single;
        else
            ++over_seeds, seeds.insert(mean.n);
    }
    std::string n_text;
    for (int n : seeds) n_text += (n_text.empty() ? "" : ", ") + std::to_string(n);
    std::vector<std::string> parts;
    if (over_seeds) parts.push_back("standard error over n = " + n_text + " seeds");
    if (single) parts.push_back(over_seeds ? "where one seed ran, the block error of that run"
                                           : "one seed: the block error of each point's own run, not the seed-to-seed scatter");
    if (none) parts.push_back(std::string(over_seeds || single ? "none where " : "none: ") + "no error was computed (one seed)");
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? "; " : "") + parts[i];
    return out.empty() ? "none" : out;
}

std::string run_setup_text(const CampaignSummary& summary) {
    std::set<int> counts, seeds;
    std::set<std::pair<double, double>> windows;
    for (const RunData& run : summary.data.runs) {
        if (run.particle_count) counts.insert(*run.particle_count);
        if (run.window_start_fraction && run.window_end_fraction) windows.insert({*run.window_start_fraction, *run.window_end_fraction});
    }
    for (const FlowPoint& point : summary.points)
        if (point.q_kg_s.valid()) seeds.insert(point.q_kg_s.n);
    const auto list = [](const auto& values, const auto& text) {
        std::string out;
        for (const auto& v : values) out += (out.empty() ? "" : ", ") + text(v);
        return out;
    };
    std::vector<std::string> parts;
    if (!counts.empty()) parts.push_back("N = " + list(counts, [](int n) { return std::to_string(n); }) + " grains");
    if (!windows.empty())
        parts.push_back("Q over " + list(windows, [](const std::pair<double, double>& w) {
                            return number_text(100 * w.first) + "-" + number_text(100 * w.second) + " %";
                        }) + " of the discharged mass (clog intervals excluded)");
    if (!seeds.empty()) parts.push_back(list(seeds, [](int n) { return std::to_string(n); }) + " seed(s) per point");
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? "; " : "") + parts[i];
    return out.empty() ? "" : " " + out + ".";
}

std::string number_text(double value) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", value);
    return b;
}

std::string number_slug(double value) {
    std::string s = number_text(value);
    for (char& c : s)
        if (c == '.') c = 'p';
        else if (c == '-') c = 'm';
    return s;
}

std::string index_clause(int block, const std::string& columns, const std::string& style) {
    return "data index " + std::to_string(block) + " using " + columns + " " + style;
}

std::string title_of(const std::string& text) { return "title " + gnuplot_quote(text) + " noenhanced"; }

double error_or_zero(const SeedMean& mean, double scale) { return mean.error ? scale * *mean.error : 0.0; }

// Tics on the frequency axis: 0 to the fastest rotation, a little room either side.
std::string frequency_axis(const std::vector<double>& frequencies) {
    Extent e;
    for (double f : frequencies) e.add(f);
    if (e.empty()) return "";
    const double hi = std::max(e.hi, 0.1);
    char b[120];
    std::snprintf(b, sizeof b, "set xrange [%.4g:%.4g]\nset xtics 0,%.4g\n", -0.06 * hi, 1.06 * hi, nice_step(hi, 3));
    return b;
}

std::string key_above(int entries, double width_cm, double& top_cm, double entry_cm) {
    // Entries of up to entry_cm at 6 pt ("D = 40 mm" and its sample: 2.6 cm); the rows they need
    // sit above the panels, clear of the data.
    const int per_row = std::max(1, static_cast<int>(width_cm / entry_cm));
    const int rows = std::max(1, (entries + per_row - 1) / per_row);
    top_cm += 0.32 * rows;
    char b[200];
    std::snprintf(b, sizeof b,
                  // Vertical with maxrows: gnuplot fills the columns it needs (a horizontal key placed
                  // `at` a point ignores maxcols).
                  "set key at screen 0.5, screen 0.995 center top vertical maxrows %d Left reverse "
                  "samplen 1.5 width 1 spacing 0.9 font \",6\"\n",
                  rows);
    return b;
}

double PanelGrid::panel_width_cm() const {
    return (width_cm - margins.left_cm - margins.right_cm - (columns - 1) * margins.x_spacing_cm) / columns;
}

double PanelGrid::panel_height_cm() const {
    return (height_cm - margins.bottom_cm - margins.top_cm - (rows - 1) * margins.y_spacing_cm) / rows;
}

std::string PanelGrid::layout() const {
    char b[200];
    std::snprintf(b, sizeof b, "set multiplot layout %d,%d margins %.4f,%.4f,%.4f,%.4f spacing %.4f,%.4f\n", rows,
                  columns, margins.left_cm / width_cm, 1 - margins.right_cm / width_cm, margins.bottom_cm / height_cm,
                  1 - margins.top_cm / height_cm, margins.x_spacing_cm / width_cm, margins.y_spacing_cm / height_cm);
    return b;
}

std::string PanelGrid::xlabel(const std::string& text) const {
    char at[64];
    std::snprintf(at, sizeof at, " at graph 0.5, graph %.4f center", -0.85 / panel_height_cm());
    return "set label 3 " + gnuplot_quote(text) + at + "\n";
}

std::string PanelGrid::ylabel(const std::string& text) const {
    char at[64];
    std::snprintf(at, sizeof at, " at graph %.4f, graph 0.5 center rotate by 90", -1.4 / panel_width_cm());
    return "set label 4 " + gnuplot_quote(text) + at + "\n";
}

std::string PanelGrid::outer_labels(int panel, int panels, const std::string& x, const std::string& y) const {
    const bool nothing_below = panel + columns >= panels;
    return (nothing_below ? xlabel(x) : std::string()) + (panel % columns == 0 ? ylabel(y) : std::string());
}

std::string PanelGrid::inset(int panel, double x0, double x1, double y0, double y1) const {
    const int row = panel / columns, col = panel % columns;
    const double pw = panel_width_cm(), ph = panel_height_cm();
    const double left = margins.left_cm + col * (pw + margins.x_spacing_cm);
    const double bottom = height_cm - margins.top_cm - row * (ph + margins.y_spacing_cm) - ph;
    char b[240];
    std::snprintf(b, sizeof b, "set lmargin at screen %.4f\nset rmargin at screen %.4f\nset bmargin at screen %.4f\nset tmargin at screen %.4f\n",
                  (left + x0 * pw) / width_cm, (left + x1 * pw) / width_cm, (bottom + y0 * ph) / height_cm, (bottom + y1 * ph) / height_cm);
    return b;
}

double grid_height(int rows, double panel_height_cm, const PanelMargins& margins) {
    return rows * panel_height_cm + (rows - 1) * margins.y_spacing_cm + margins.bottom_cm + margins.top_cm;
}

std::string panel_reset() {
    return "unset label\nunset logscale\nunset arrow\nset autoscale\nset xtics autofreq\nset ytics autofreq\n"
           "unset mxtics\nunset mytics\nset key default\n"
           "set key top right Left reverse samplen 1.5 spacing 0.9 font \",6\"\nset format x '%h'\nset format y '%h'\n";
}

std::string panel_label(int index, const std::string& text) {
    const std::string letter = index >= 0 && index < 26 ? std::string("(") + static_cast<char>('a' + index) + ") " : "";
    // Above the panel's top-left corner, outside the data (PanelMargins leave room for it).
    return "set label 1 " + gnuplot_quote(letter + text) + " at graph 0,1.06 left front noenhanced font \",7\"\n";
}

std::string plot_or_empty(const std::vector<std::string>& clauses, const std::string& empty_text) {
    if (clauses.empty())
        return "unset logscale\nset xrange [0:1]\nset yrange [0:1]\nunset xtics\nunset ytics\nunset xlabel\nset label 2 " +
               gnuplot_quote(empty_text) + " at graph 0.5,0.5 center noenhanced font \",6\"\nplot NaN notitle\nset xtics\nset ytics\n";
    return "plot " + join_clauses(clauses) + "\n";
}

void Extent::add(double value, double error) {
    if (!std::isfinite(value)) return;
    const double e = std::isfinite(error) ? std::abs(error) : 0.0;
    lo = std::min(lo, value - e);
    hi = std::max(hi, value + e);
}

double nice_step(double span, int target) {
    if (!(span > 0)) return 1.0;
    const double raw = span / target, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double n = raw / magnitude;
    return (n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10) * magnitude;
}

std::string linear_axis(char axis, const Extent& extent, double pad_low, double pad_high, int tics) {
    if (extent.empty()) return "";
    double lo = extent.lo, hi = extent.hi;
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
        const double half = std::max(0.05 * std::abs(hi), 1e-6);
        lo -= half, hi += half;
    }
    const double span = hi - lo;
    lo -= pad_low * span;
    hi += pad_high * span;
    char b[160];
    std::snprintf(b, sizeof b, "set %crange [%.6g:%.6g]\nset %ctics %.6g\n", axis, lo, hi, axis, nice_step(hi - lo, tics));
    return b;
}

std::string log_axis(char axis, const Extent& extent, double pad_high) {
    if (extent.empty() || !(extent.lo > 0)) return std::string("set logscale ") + axis + "\n";
    const double factor = std::pow(extent.hi / extent.lo, 0.06) * 1.02;
    char b[160];
    std::snprintf(b, sizeof b, "set logscale %c\nset %crange [%.6g:%.6g]\nset m%ctics 10\n", axis, axis,
                  extent.lo / factor, extent.hi * factor * std::pow(extent.hi / extent.lo, pad_high), axis);
    return b;
}

}  // namespace silo::reports
