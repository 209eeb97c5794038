#include "reports/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

constexpr const char* kQLabel = "{/:Italic Q} (g s^{-1})";
constexpr const char* kFLabel = "{/:Italic f} (Hz)";
constexpr const char* kDLabel = "{/:Italic D} (mm)";

int columns_for(std::size_t panels) { return panels <= 1 ? 1 : 2; }
int rows_for(std::size_t panels) {
    return std::max(1, static_cast<int>((panels + columns_for(panels) - 1) / columns_for(panels)));
}





// Tics for a logarithmic D axis: round values inside the range (gnuplot's defaults on a
// range narrower than a decade show a single label).
std::string log_orifice_tics(double lo, double hi, char axis = 'x') {
    static const double nice[] = {2, 3, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200, 300, 500, 1000, 2000, 5000};
    std::string s = std::string("set ") + axis + "tics (";
    bool first = true;
    for (double v : nice)
        if (v >= lo / 1.15 && v <= hi * 1.15) {
            s += (first ? "" : ", ") + number_text(v);
            first = false;
        }
    if (first) return std::string("set ") + axis + "tics\n";
    return s + ")\nset m" + axis + "tics 10\n";
}

// Experimental points matched to a campaign shape, if any.
std::vector<const ExperimentPoint*> experiment_for(const CampaignSummary& s, const std::string& shape) {
    std::vector<const ExperimentPoint*> out;
    for (const ExperimentPoint& e : s.experiment)
        if (const ShapeInfo* m = match_experiment_shape(s.data, e.point.shape); m && m->label == shape) out.push_back(&e);
    return out;
}

// ---- Fig. 2 ------------------------------------------------------------------------------------

// One colour per D across all panels, so that one key serves the figure; the orifices drawn.
struct OrificeColours {
    std::map<double, int> style_of_d;
    std::set<double> drawn_d;
};

OrificeColours orifice_colours(const CampaignSummary& s) {
    OrificeColours colours;
    for (double D : s.orifices) colours.style_of_d[D] = line_style(colours.style_of_d.size());
    for (const FlowPoint& p : s.points)
        if (p.q_kg_s.valid()) colours.drawn_d.insert(p.point.orifice_mm);
    return colours;
}

// The shape's simulated Q(f), a curve per D; adds the orifices drawn to in_panel.
std::vector<std::string> simulated_q_of_f(const CampaignSummary& s, const ShapeInfo& shape, OrificeColours& colours,
                                          bool key_drawn, DataBlocks& data, Extent& y, std::set<double>& in_panel) {
    std::vector<std::string> clauses;
    for (double D : s.orifices) {
        std::vector<const FlowPoint*> curve;
        for (const FlowPoint& p : s.points)
            if (p.point.shape == shape.label && p.point.orifice_mm == D && p.q_kg_s.valid()) curve.push_back(&p);
        if (curve.empty()) continue;
        in_panel.insert(D);
        const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm: f (Hz), Q (g/s), error (g/s)");
        for (const FlowPoint* p : curve) {
            data.row({p->point.rotation_hz, 1e3 * p->q_kg_s.mean, error_or_zero(p->q_kg_s, 1e3)});
            y.add(1e3 * p->q_kg_s.mean, error_or_zero(p->q_kg_s, 1e3));
        }
        clauses.push_back(index_clause(block, "1:2:3",
                                       "with yerrorlines ls " + std::to_string(colours.style_of_d[D]) + " " +
                                           (key_drawn ? "notitle" : title_of("D = " + number_text(D) + " mm"))));
    }
    return clauses;
}

// The shape's measured Q(f), a set of points per D in the colour of the simulated D nearest it.
void add_measured_q_of_f(const CampaignSummary& s, const ShapeInfo& shape, const OrificeColours& colours,
                         DataBlocks& data, Extent& y, std::vector<std::string>& clauses) {
    bool first_experiment = true;
    std::map<double, std::vector<const ExperimentPoint*>> measured;
    for (const ExperimentPoint* e : experiment_for(s, shape.label)) measured[e->point.orifice_mm].push_back(e);
    for (const auto& [D, list] : measured) {
        const int block = data.begin(shape.label + ", experiment, D = " + number_text(D) + " mm: f, Q, error");
        for (const ExperimentPoint* e : list) {
            data.row({e->point.rotation_hz, e->q_g_s, e->error_g_s.value_or(0.0)});
            y.add(e->q_g_s, e->error_g_s.value_or(0.0));
        }
        int style = 7;
        for (const auto& [d_sim, st] : colours.style_of_d)
            if (std::abs(d_sim - D) <= 0.5) style = st;
        clauses.push_back(index_clause(block, "1:2:3",
                                       "with yerrorbars ls " + std::to_string(style) + " pt 6 ps 0.6 " +
                                           (first_experiment ? title_of("experiment") : "notitle")));
        first_experiment = false;
    }
}

// Panel k of Fig. 2 (shape k), appended to body; true when it drew (and so its key, if due).
bool q_of_f_panel(const CampaignSummary& s, int k, OrificeColours& colours, const PanelGrid& grid,
                  const std::string& key, bool key_drawn, DataBlocks& data, std::string& body) {
    const int panels = static_cast<int>(s.data.shapes.size());
    const ShapeInfo& shape = s.data.shapes[k];
    Extent y;
    std::set<double> in_panel;
    std::vector<std::string> clauses = simulated_q_of_f(s, shape, colours, key_drawn, data, y, in_panel);
    if (clauses.empty()) {
        body += panel_reset() + panel_label(k, shape_notation(s, shape)) + plot_or_empty({}, "no finished runs");
        return false;
    }
    add_measured_q_of_f(s, shape, colours, data, y, clauses);
    if (!key_drawn)  // entries for orifices this panel lacks, so the one key lists them all
        for (double D : colours.drawn_d)
            if (!in_panel.count(D))
                clauses.push_back("keyentry with yerrorlines ls " + std::to_string(colours.style_of_d[D]) + " " +
                                  title_of("D = " + number_text(D) + " mm"));
    body += panel_reset() + panel_label(k, shape_notation(s, shape)) + grid.outer_labels(k, panels, kFLabel, kQLabel);
    body += frequency_axis(s.frequencies) + linear_axis('y', y, 0.06, 0.08);
    body += key_drawn ? "unset key\n" : key;
    body += plot_or_empty(clauses, "no finished runs");
    return true;
}

std::string q_of_f_caption(const CampaignSummary& s, const std::set<double>& drawn_d) {
    std::vector<SeedMean> drawn;
    for (const FlowPoint& p : s.points) drawn.push_back(p.q_kg_s);
    std::string orifices;
    for (double D : drawn_d) orifices += (orifices.empty() ? "" : ", ") + number_text(D);
    std::string caption =
        "Q (mean over seeds) against the bottom's rotation frequency f; one panel per shape (L/d), "
        "one colour per orifice diameter D (";
    caption += orifices + " mm; key above). Error bars: " + error_kind_text(drawn) +
               ". Each panel has its own Q range (a tick step of a few g/s is not a large change)." + run_setup_text(s);
    if (!s.experiment.empty()) caption += " Open symbols: experiment (--experiment).";
    return caption;
}

// ---- Fig. 3 ------------------------------------------------------------------------------------

// Fixed D/d*: the interpolated ratios; fixed D: orifices that two or more shapes share (a single
// shape: its own orifices).
struct DropRiseGroups {
    std::map<double, std::vector<const RatioAtRelativeOrifice*>> by_relative;
    std::map<double, std::vector<const DropRise*>> by_orifice;
};

DropRiseGroups drop_rise_groups(const CampaignSummary& s) {
    DropRiseGroups g;
    for (const RatioAtRelativeOrifice& r : s.relative) g.by_relative[r.d_over_dstar].push_back(&r);
    for (const DropRise& c : s.curves) g.by_orifice[c.orifice_mm].push_back(&c);
    for (auto it = g.by_orifice.begin(); it != g.by_orifice.end();)
        it = it->second.size() < 2 ? g.by_orifice.erase(it) : std::next(it);
    if (g.by_relative.empty() && g.by_orifice.empty())
        for (const DropRise& c : s.curves) g.by_orifice[c.orifice_mm].push_back(&c);
    return g;
}

// A series of Fig. 3: its data block, key title, line (dashed at fixed D) and number of L/d.
struct DropRiseSeries {
    int block;
    std::string title;
    bool dashed;
    int style;
    std::size_t points;
};

// The series' data blocks, in data; x, drop and rise take the extents of what they hold.
std::vector<DropRiseSeries> drop_rise_series(const CampaignSummary& s, const DropRiseGroups& g, DataBlocks& data,
                                             Extent& x, Extent& drop, Extent& rise) {
    std::vector<DropRiseSeries> series;
    int style = 0;
    const auto add_row = [&](double aspect, const SeedMean& d, const SeedMean& r) {
        data.row({aspect, d.mean, error_or_zero(d, 1), r.mean, error_or_zero(r, 1)});
        x.add(aspect);
        drop.add(d.mean, error_or_zero(d, 1));
        rise.add(r.mean, error_or_zero(r, 1));
    };
    for (const auto& [ratio, list] : g.by_relative) {
        const int block = data.begin("fixed D/d* = " + number_text(ratio) + ": L/d, Qmin/Q0, error, Qtop/Qmin, error");
        for (const RatioAtRelativeOrifice* r : list) add_row(r->aspect_ratio, r->drop, r->rise);
        series.push_back({block, "D/d* = " + number_text(ratio), false, line_style(style++), list.size()});
    }
    for (const auto& [D, list] : g.by_orifice) {
        const int block = data.begin("fixed D = " + number_text(D) + " mm: L/d, Qmin/Q0, error, Qtop/Qmin, error");
        for (const DropRise* c : list) {
            const ShapeInfo* shape = s.data.shape(c->shape);
            add_row(shape ? shape->aspect_ratio : 0.0, c->drop, c->rise);
        }
        series.push_back({block, "D = " + number_text(D) + " mm", true, line_style(style++), list.size()});
    }
    return series;
}

// The plot command of panel 0 (drop) or 1 (rise); few_points is set when a series is drawn
// without a line.
std::string drop_rise_plot(const std::vector<DropRiseSeries>& series, int panel, bool& few_points) {
    std::vector<std::string> clauses;
    for (const DropRiseSeries& ser : series) {
        const std::string columns = panel == 0 ? "1:2:3" : "1:4:5", ls = std::to_string(ser.style);
        // Solid error bars always; a line (dashed at fixed D) only through three or more
        // points: two points joined would suggest a trend that two points cannot show.
        if (ser.points >= 3)
            clauses.push_back(index_clause(ser.block, panel == 0 ? "1:2" : "1:4",
                                           "with lines ls " + ls + (ser.dashed ? " dt 2" : "") + " notitle"));
        else
            few_points = true;
        clauses.push_back(index_clause(
            ser.block, columns, "with yerrorbars ls " + ls + " " + (panel == 0 ? title_of(ser.title) : "notitle")));
    }
    return plot_or_empty(clauses, "no data");
}

std::string drop_rise_caption(const CampaignSummary& s, double f_top, bool fixed_relative, bool few_points) {
    std::vector<SeedMean> ratios;
    for (const DropRise& c : s.curves) ratios.push_back(c.drop), ratios.push_back(c.rise);
    std::string caption =
        "(a) Q_min / Q(f = 0) and (b) Q(f_top) / Q_min against L/d; Q_min is the smallest mean Q "
        "over f, f_top = ";
    caption += number_text(f_top) +
               " Hz. Lines: fixed D/d* (linearly interpolated in D/d* between the campaign's "
               "orifices); dashed: fixed D. Error bars: propagated from Q's errors; ";
    caption += error_kind_text(ratios) + ".";
    if (!fixed_relative)
        caption += " No fixed-D/d* series: it needs, for two shapes, orifices on both sides of a whole D/d*.";
    if (few_points) caption += " A series of fewer than three L/d is drawn as points without a line.";
    return caption;
}

// ---- Figs. 4 and 5 -----------------------------------------------------------------------------

bool has_positive_q(const FlowPoint& p) { return p.q_kg_s.valid() && p.q_kg_s.mean > 0; }

// The same axes in every panel, so that panels compare at a glance. A campaign of one orifice (or
// a narrow range) still gets a readable D axis, and the D^(5/2) line a visible length: at least a
// factor of two in D.
struct OrificeAxes {
    Extent x, y;
    bool one_orifice = false;
};

OrificeAxes orifice_axes(const CampaignSummary& s) {
    OrificeAxes axes;
    for (const FlowPoint& p : s.points)
        if (has_positive_q(p)) {
            axes.x.add(p.point.orifice_mm);
            // The error bars inside the panel, where the log axis allows (a bar reaching 0 does not).
            const double e = error_or_zero(p.q_kg_s, 1e3), q = 1e3 * p.q_kg_s.mean;
            axes.y.add(q, e < q ? e : 0.0);
        }
    for (const ExperimentPoint& e : s.experiment)
        if (e.q_g_s > 0) axes.x.add(e.point.orifice_mm), axes.y.add(e.q_g_s);
    axes.one_orifice = axes.x.hi < 1.05 * axes.x.lo;
    if (axes.x.hi < 2 * axes.x.lo) {
        const double centre = std::sqrt(axes.x.lo * axes.x.hi), half = std::sqrt(2.0);
        axes.x.add(centre / half), axes.x.add(centre * half);
    }
    return axes;
}

// What one panel (one f) of Fig. 4 or 5 holds: its plot clauses, and the sum of log(Q / D^(5/2))
// over its points for the reference line.
struct OrificePanel {
    double f = 0;
    bool semilog = false;
    bool key_drawn = false;
    std::vector<std::string> clauses;
    double log_sum = 0;
    int log_count = 0;
};

// The shape's fit: Beverloo for spheres (log-log), the exponential for rods (semilog).
void add_orifice_fit(const CampaignSummary& s, const ShapeInfo& shape, const std::string& ls, DataBlocks& data,
                     OrificePanel& panel) {
    const ShapeFits* fits = s.fit(shape.label, panel.f);
    if (!fits) return;
    const FitResult& fit = panel.semilog ? fits->exponential : fits->beverloo;
    if (!fit.ok) return;
    const int fit_block =
        data.begin(shape.label + ", f = " + number_text(panel.f) + " Hz: " + fit.model + " fit, D (mm), Q (g/s)");
    const double rho_b = s.options.bulk_packing_fraction * shape.density;
    for (int i = 0; i <= 40; ++i) {
        const double t = i / 40.0;
        if (panel.semilog) {
            const double D = fit.x_min + (fit.x_max - fit.x_min) * t;  // mm
            data.row({D, evaluate_exponential(fit, D)});
        } else {
            const double D = fit.x_min + (fit.x_max - fit.x_min) * t;  // m
            data.row({1e3 * D, 1e3 * evaluate_beverloo(fit, D, 1e-3 * shape.d_mm, rho_b, s.options.gravity)});
        }
    }
    panel.clauses.push_back(index_clause(fit_block, "1:2", "with lines ls " + ls + " lw 0.8 dt 3 notitle"));
}

// Shape j's simulated Q(D) at the panel's f, its fit and its measured Q(D).
void add_shape_q_of_d(const CampaignSummary& s, std::size_t j, DataBlocks& data, OrificePanel& panel) {
    const ShapeInfo& shape = s.data.shapes[j];
    const double f = panel.f;
    const std::string ls = std::to_string(line_style(j));
    std::vector<const FlowPoint*> curve;
    for (const FlowPoint& p : s.points)
        if (p.point.shape == shape.label && same_value(p.point.rotation_hz, f) && has_positive_q(p))
            curve.push_back(&p);
    if (!curve.empty()) {
        const int block = data.begin(shape.label + ", f = " + number_text(f) + " Hz: D (mm), Q (g/s), error");
        for (const FlowPoint* p : curve) {
            data.row({p->point.orifice_mm, 1e3 * p->q_kg_s.mean, error_or_zero(p->q_kg_s, 1e3)});
            panel.log_sum += std::log(1e3 * p->q_kg_s.mean) - 2.5 * std::log(p->point.orifice_mm);
            ++panel.log_count;
        }
        panel.clauses.push_back(index_clause(block, "1:2:3",
                                             std::string(curve.size() >= 2 ? "with yerrorlines" : "with yerrorbars") +
                                                 " ls " + ls + " " +
                                                 (panel.key_drawn ? "notitle" : title_of(shape_notation(s, shape)))));
    }
    add_orifice_fit(s, shape, ls, data, panel);
    std::vector<const ExperimentPoint*> measured;
    for (const ExperimentPoint* e : experiment_for(s, shape.label))
        if (std::abs(e->point.rotation_hz - f) <= 0.005 && e->q_g_s > 0) measured.push_back(e);
    if (!measured.empty()) {
        const int block = data.begin(shape.label + ", experiment, f = " + number_text(f) + " Hz: D, Q, error");
        for (const ExperimentPoint* e : measured) data.row({e->point.orifice_mm, e->q_g_s, e->error_g_s.value_or(0.0)});
        panel.clauses.push_back(
            index_clause(block, "1:2:3",
                         "with yerrorbars ls " + ls + " pt 6 ps 0.6 " +
                             (panel.key_drawn ? "notitle" : title_of(shape_notation(s, shape) + " (exp.)"))));
    }
}

// D^(5/2) through the geometric mean of the panel's points.
void add_reference_line(const Extent& x_all, DataBlocks& data, OrificePanel& panel) {
    const double a = std::exp(panel.log_sum / panel.log_count);
    const int block = data.begin("f = " + number_text(panel.f) + " Hz: reference line Q = A D^(5/2)");
    // Many points: gnuplot leaves out a segment whose two ends both lie outside the panel.
    for (int i = 0; i <= 40; ++i) {
        const double D = x_all.lo * std::pow(x_all.hi / x_all.lo, i / 40.0);
        data.row({D, a * std::pow(D, 2.5)});
    }
    panel.clauses.push_back(
        index_clause(block, "1:2",
                     std::string("with lines ls 100 ") + (panel.key_drawn ? "notitle" : "title '{/:Italic D}^{5/2}'")));
}

// Panel k (frequency k) of Fig. 4 (log-log) or 5 (semilog), appended to body; true when it
// plotted something (and so its key, if due).
bool q_of_d_panel(const CampaignSummary& s, int k, bool semilog, const OrificeAxes& axes, const PanelGrid& grid,
                  const std::string& key, bool key_drawn, DataBlocks& data, std::string& body) {
    const int panels = static_cast<int>(s.frequencies.size());
    const Extent &x_all = axes.x, &y_all = axes.y;
    OrificePanel panel;
    panel.f = s.frequencies[k];
    panel.semilog = semilog;
    panel.key_drawn = key_drawn;
    for (std::size_t j = 0; j < s.data.shapes.size(); ++j) add_shape_q_of_d(s, j, data, panel);
    if (!semilog && panel.log_count > 0) add_reference_line(x_all, data, panel);
    body += panel_reset() + panel_label(k, "f = " + number_text(panel.f) + " Hz") +
            grid.outer_labels(k, panels, kDLabel, kQLabel);
    if (semilog)
        body += linear_axis('x', x_all, 0.05, 0.05, 4) + log_axis('y', y_all, 0.05);
    else
        body += log_axis('x', x_all) + log_orifice_tics(x_all.lo, x_all.hi) + log_axis('y', y_all, 0.05);
    // Round Q values on a log axis spanning less than a decade (gnuplot's own show one).
    if (!y_all.empty() && y_all.hi < 10 * y_all.lo) body += log_orifice_tics(y_all.lo, y_all.hi, 'y');
    body += key_drawn ? "unset key\n" : key;
    body += plot_or_empty(panel.clauses, "no data at this f");
    return !panel.clauses.empty();
}

std::string q_of_d_caption(const CampaignSummary& s, bool semilog, const OrificeAxes& axes) {
    std::vector<SeedMean> drawn;
    for (const FlowPoint& p : s.points) drawn.push_back(p.q_kg_s);
    const std::string errors = " Error bars: " + error_kind_text(drawn) + "." + run_setup_text(s);
    const std::string measured = s.experiment.empty() ? "" : " Open symbols: experiment.";
    const std::string single =
        axes.one_orifice ? " The campaign ran one orifice (D = " + number_text(std::sqrt(axes.x.lo * axes.x.hi)) +
                               " mm): no dependence on D can be read from it, and no fit is made."
                         : "";
    if (semilog)
        return "Q against D on a logarithmic Q axis, one panel per f, one colour per shape. Dotted: the exponential "
               "fit Q = A exp(kappa D) of rods over the smaller orifices (fits table)." +
               measured + errors + single;
    return "Q against D in log-log, one panel per f, one colour per shape. Dashed: the slope D^(5/2), through "
           "the geometric mean of the panel's points; dotted: the Beverloo fit of spheres." +
           measured + errors + single;
}

// Fig. 4 (log-log) or Fig. 5 (semilog): its data blocks and script, and its height.
void q_of_d_figure(const CampaignSummary& s, bool semilog, const OrificeAxes& axes, DataBlocks& data, std::string& body,
                   double& height) {
    const int panels = static_cast<int>(s.frequencies.size()), columns = columns_for(panels), rows = rows_for(panels);
    PanelMargins margins;
    // Entries: the shapes, their experiments, the D^(5/2) line.
    int entries = static_cast<int>(s.data.shapes.size()) + (semilog ? 0 : 1);
    for (const ShapeInfo& shape : s.data.shapes) entries += !experiment_for(s, shape.label).empty();
    const std::string key = key_above(entries, kSingleColumnCm, margins.top_cm);
    height = grid_height(rows, 3.2, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    body = grid.layout();
    bool key_drawn = false;
    for (int k = 0; k < panels; ++k)
        if (q_of_d_panel(s, k, semilog, axes, grid, key, key_drawn, data, body)) key_drawn = true;
    body += "unset multiplot\n";
}

}  // namespace

// ------------------------------------------------------------------------------------------------

void add_flow_rate_vs_frequency(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig02_q_vs_f", title = "Flow rate against rotation frequency (paper Fig. 2)";
    if (s.data.shapes.empty()) return plan.skip(name, title, "the campaign has no discharge tasks");
    const bool any = std::any_of(s.points.begin(), s.points.end(), [](const FlowPoint& p) { return p.q_kg_s.valid(); });
    if (!any) return plan.skip(name, title, "no finished discharge with a stationary flow rate yet");

    OrificeColours colours = orifice_colours(s);
    DataBlocks data;
    const int panels = static_cast<int>(s.data.shapes.size()), columns = columns_for(panels), rows = rows_for(panels);
    PanelMargins margins;
    const std::string key = key_above(static_cast<int>(colours.drawn_d.size()) + (s.experiment.empty() ? 0 : 1),
                                      kSingleColumnCm, margins.top_cm);
    const double height = grid_height(rows, 3.4, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool key_drawn = false;
    for (int k = 0; k < panels; ++k)
        if (q_of_f_panel(s, k, colours, grid, key, key_drawn, data, body)) key_drawn = true;
    body += "unset multiplot\n";
    plan.add({name, title, q_of_f_caption(s, colours.drawn_d), kSingleColumnCm, height, data.str(), body});
}

// ------------------------------------------------------------------------------------------------

void add_drop_and_rise(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig03_drop_rise", title = "Drop and rise of Q(f) against L/d (paper Fig. 3)";
    if (s.curves.empty()) return plan.skip(name, title, "no (shape, D) has Q at f = 0 and at another frequency yet");

    DataBlocks data;
    const DropRiseGroups groups = drop_rise_groups(s);
    Extent x, drop, rise;
    const std::vector<DropRiseSeries> series = drop_rise_series(s, groups, data, x, drop, rise);
    double f_top = 0;
    for (const DropRise& c : s.curves) f_top = std::max(f_top, c.f_top);

    PanelMargins margins{1.75, 0.3, 1.1, 0.45, 1.2, 0.85};
    const std::string key = key_above(static_cast<int>(series.size()), kSingleColumnCm, margins.top_cm);
    const double height = grid_height(2, 3.2, margins);
    const PanelGrid grid{2, 1, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool few_points = false;
    for (int panel = 0; panel < 2; ++panel) {
        const std::string plot = drop_rise_plot(series, panel, few_points);
        body += panel_reset() + panel_label(panel, panel == 0 ? "drop" : "rise");
        if (panel == 1) body += grid.xlabel("{/:Italic L}/{/:Italic d}");
        body += grid.ylabel(panel == 0 ? "{/:Italic Q}_{min} / {/:Italic Q}_0"
                                       : "{/:Italic Q}_{" + number_text(f_top) + " Hz} / {/:Italic Q}_{min}");
        body += linear_axis('x', x, 0.08, 0.08, 4) + linear_axis('y', panel == 0 ? drop : rise, 0.1, 0.1, 4);
        body += panel == 0 ? key : "unset key\n";
        body += plot;
    }
    body += "unset multiplot\n";
    const std::string caption = drop_rise_caption(s, f_top, !groups.by_relative.empty(), few_points);
    plan.add({name, title, caption, kSingleColumnCm, height, data.str(), body});
}

// ------------------------------------------------------------------------------------------------

void add_flow_rate_vs_orifice(const CampaignSummary& s, FigurePlan& plan) {
    const std::string log_name = "fig04_q_vs_d_loglog", log_title = "Flow rate against orifice size, log-log (paper Fig. 4)";
    const std::string exp_name = "fig05_q_vs_d_semilog", exp_title = "Flow rate against orifice size, semilog (paper Fig. 5)";
    if (!std::any_of(s.points.begin(), s.points.end(), has_positive_q)) {
        plan.skip(log_name, log_title, "no finished discharge with a stationary flow rate yet");
        plan.skip(exp_name, exp_title, "no finished discharge with a stationary flow rate yet");
        return;
    }
    const OrificeAxes axes = orifice_axes(s);
    for (int semilog = 0; semilog < 2; ++semilog) {
        DataBlocks data;
        std::string body;
        double height = 0;
        q_of_d_figure(s, semilog, axes, data, body, height);
        plan.add({semilog ? exp_name : log_name, semilog ? exp_title : log_title, q_of_d_caption(s, semilog, axes),
                  kSingleColumnCm, height, data.str(), body});
    }
}

}  // namespace silo::reports
