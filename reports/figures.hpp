// The paper's figures built from a campaign summary (gnuplot scripts + data, see gnuplot.hpp).
// A figure that has no data at all is not drawn but listed, with the reason, as missing; a
// figure with some data draws what there is and marks empty panels "no data".
#pragma once

#include <string>
#include <vector>

#include "reports/gnuplot.hpp"
#include "reports/summary.hpp"

namespace silo::reports {

struct MissingFigure {
    std::string name;
    std::string title;
    std::string reason;
};

struct FigurePlan {
    std::vector<Figure> figures;
    std::vector<MissingFigure> missing;

    void add(Figure figure) { figures.push_back(std::move(figure)); }
    void skip(std::string name, std::string title, std::string reason) {
        missing.push_back({std::move(name), std::move(title), std::move(reason)});
    }
};

// Fig. 2: Q against f, a panel per shape, a curve per D (experiment overlaid when given).
void add_flow_rate_vs_frequency(const CampaignSummary& summary, FigurePlan& plan);
// Fig. 3: Q_min / Q(0) and Q(f_top) / Q_min against L/d at fixed D/d* (lines) and fixed D (dashed).
void add_drop_and_rise(const CampaignSummary& summary, FigurePlan& plan);
// Figs. 4 and 5: Q against D, a panel per f, a curve per shape; log-log with the D^(5/2) line
// (and the Beverloo fit of spheres), semilog with the exponential fits of rods.
void add_flow_rate_vs_orifice(const CampaignSummary& summary, FigurePlan& plan);
// Figs. 8 and 9, one pair per D: <phi>, <v_z>, <p_k> and <O_zz>, <O_rr>, <O_tt>, <S> against f.
void add_orifice_averages(const CampaignSummary& summary, FigurePlan& plan);
// Fig. 10, one per D: a_eff/g against z/D, f = 0 (solid) against a rotating bottom (dashed).
void add_acceleration_profiles(const CampaignSummary& summary, FigurePlan& plan);

// A shape in the paper's notation: "spheres", "L/d = 3.3" (with the label when two shapes of
// the campaign share it).
std::string shape_notation(const CampaignSummary& summary, const ShapeInfo& shape);
std::string shape_notation(const CampaignSummary& summary, const std::string& label);
// What the error bars of these values are, for a caption: "standard error over n = 3 seeds",
// "the block error of that single run ...", "none ..." (one kind or a list of them).
std::string error_kind_text(const std::vector<SeedMean>& values);
// What the runs behind Q are, for a caption: "N = 10000 grains; Q over 10-40 % of the mass;
// 1 seed per point" (only what the tasks' parameters say).
std::string run_setup_text(const CampaignSummary& summary);

// Number text for labels and file names: "%.4g" ("60", "54.5", "0.16").
std::string number_text(double value);
// For file names: "54.5" -> "54p5".
std::string number_slug(double value);

// Space around and between the panels of a grid, in cm of the printed figure (room for tick
// labels and axis labels at 8 pt).
struct PanelMargins {
    double left_cm = 1.75, right_cm = 0.25, bottom_cm = 1.1, top_cm = 0.45;
    double x_spacing_cm = 1.6, y_spacing_cm = 1.05;  // tick labels below, the next panel's label above
};
// A rows x columns grid of equal panels on a figure of the given size.
struct PanelGrid {
    int rows = 1, columns = 1;
    double width_cm = kSingleColumnCm, height_cm = 6.0;
    PanelMargins margins;

    double panel_width_cm() const;
    double panel_height_cm() const;
    std::string layout() const;  // the `set multiplot layout ...` line
    // Axis labels at fixed distances from the panel's frame. gnuplot's own xlabel / ylabel sit
    // beside the tick labels, so wide tick labels ("-0.35") push them off a tight page.
    std::string xlabel(const std::string& text) const;
    std::string ylabel(const std::string& text) const;
    // x label on the panels with none below them, y label on the left column.
    std::string outer_labels(int panel, int panels, const std::string& x, const std::string& y) const;
    // Margins `at screen` that put the next plot inside panel `panel` (row by row), over the
    // fractions [x0, x1] x [y0, y1] of its area: an inset. Drawn after the grid's panels.
    std::string inset(int panel, double x0, double x1, double y0, double y1) const;
};

// Columns and rows of the grid of a figure of `panels` equal panels: one column for one panel,
// else two.
int panel_grid_columns(std::size_t panels);
int panel_grid_rows(std::size_t panels);
// The label of a Q axis in g/s.
inline constexpr const char* kFlowRateAxisLabel = "{/:Italic Q} (g s^{-1})";
// The experimental points (--experiment) matched to a campaign shape, if any.
std::vector<const ExperimentPoint*> experiment_of_shape(const CampaignSummary& summary, const std::string& shape);

// Height of a grid of `rows` panels each panel_height_cm high, margins included.
double grid_height(int rows, double panel_height_cm, const PanelMargins& margins);

// Commands that clear what a previous panel set (labels, log scales, ranges, key).
std::string panel_reset();
// A panel's label in its top-left corner, drawn as plain text (names may hold markup).
std::string panel_label(int index, const std::string& text);
// The range of a panel's data (values with their error bars).
struct Extent {
    double lo = 1e300, hi = -1e300;
    void add(double value, double error = 0.0);
    bool empty() const { return lo > hi; }
};
// A step giving about `target` tics over `span`: 1, 2 or 5 times a power of ten.
double nice_step(double span, int target);
// `set Xrange` and `set Xtics` for a linear axis, padded by fractions of the span (room for
// the key above the data, say); gnuplot's own choice crowds small panels with tics.
std::string linear_axis(char axis, const Extent& extent, double pad_low = 0.06, double pad_high = 0.06, int tics = 4);
// `set logscale` with a padded range; pad_high in decades of the data's span.
std::string log_axis(char axis, const Extent& extent, double pad_high = 0.0);
// One clause of a plot command: `data index BLOCK using COLUMNS STYLE`.
std::string index_clause(int block, const std::string& columns, const std::string& style);
// `title "TEXT" noenhanced` (names may hold markup characters).
std::string title_of(const std::string& text);
double error_or_zero(const SeedMean& mean, double scale);
// Tics on the frequency axis: 0 to the fastest rotation, a little room either side.
std::string frequency_axis(const std::vector<double>& frequencies);
// A key of `entries` entries in rows above the panel grid, outside every panel, so that it never
// covers data; adds the height it needs to top_cm (the grid's top margin).
std::string key_above(int entries, double width_cm, double& top_cm, double entry_cm = 2.6);
// A `plot` command of the clauses, or an empty panel that says `empty_text`.
std::string plot_or_empty(const std::vector<std::string>& clauses, const std::string& empty_text);

}  // namespace silo::reports
