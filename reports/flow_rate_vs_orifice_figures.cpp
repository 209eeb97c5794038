// Figs. 4 and 5: Q against D, a panel per f, a curve per shape (figures.hpp).
#include <algorithm>
#include <cmath>

#include "reports/figures.hpp"

namespace silo::reports {

namespace {

constexpr const char* kDLabel = "{/:Italic D} (mm)";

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

// ---- Figs. 4 and 5 -----------------------------------------------------------------------------

bool has_positive_q(const FlowPoint& point) { return point.q_kg_s.valid() && point.q_kg_s.mean > 0; }

// The same axes in every panel, so that panels compare at a glance. A campaign of one orifice (or
// a narrow range) still gets a readable D axis, and the D^(5/2) line a visible length: at least a
// factor of two in D.
struct OrificeAxes {
    Extent x, y;
    bool one_orifice = false;
};

OrificeAxes orifice_axes(const CampaignSummary& summary) {
    OrificeAxes axes;
    for (const FlowPoint& point : summary.points)
        if (has_positive_q(point)) {
            axes.x.add(point.point.orifice_mm);
            // The error bars inside the panel, where the log axis allows (a bar reaching 0 does not).
            const double e = error_or_zero(point.q_kg_s, 1e3), q = 1e3 * point.q_kg_s.mean;
            axes.y.add(q, e < q ? e : 0.0);
        }
    for (const ExperimentPoint& e : summary.experiment)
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

// The shape's fit: Beverloo for spheres (log-log), the exponential for rods (semilog); `curve`:
// the shape's points drawn in the panel.
void add_orifice_fit(const CampaignSummary& summary, const ShapeInfo& shape, const std::string& line_style,
                     const std::vector<const FlowPoint*>& curve, DataBlocks& data, OrificePanel& panel) {
    const ShapeFits* fits = summary.fit(shape.label, panel.f);
    if (!fits) return;
    const FitResult& fit = panel.semilog ? fits->exponential : fits->beverloo;
    if (!fit.ok) return;
    const int fit_block =
        data.begin(shape.label + ", f = " + number_text(panel.f) + " Hz: " + fit.model + " fit, D (mm), Q (g/s)");
    const double rho_b = summary.options.bulk_packing_fraction * shape.density;
    // The exponential is fitted over the smaller orifices only; drawn on to the shape's largest
    // orifice at this f, it shows where Q leaves it (the paper's point: exponential at small D).
    double x_max = fit.x_max;
    if (panel.semilog)
        for (const FlowPoint* point : curve) x_max = std::max(x_max, point->point.orifice_mm);
    for (int i = 0; i <= 40; ++i) {
        const double t = i / 40.0;
        if (panel.semilog) {
            const double D = fit.x_min + (x_max - fit.x_min) * t;  // mm
            data.row({D, evaluate_exponential(fit, D)});
        } else {
            const double D = fit.x_min + (fit.x_max - fit.x_min) * t;  // m
            data.row({1e3 * D, 1e3 * evaluate_beverloo(fit, D, 1e-3 * shape.d_mm, rho_b, summary.options.gravity)});
        }
    }
    panel.clauses.push_back(index_clause(fit_block, "1:2", "with lines ls " + line_style + " lw 0.8 dt 3 notitle"));
}

// Shape j's simulated Q(D) at the panel's f, its fit and its measured Q(D).
void add_shape_q_of_d(const CampaignSummary& summary, std::size_t j, DataBlocks& data, OrificePanel& panel) {
    const ShapeInfo& shape = summary.data.shapes[j];
    const double f = panel.f;
    const std::string ls = std::to_string(line_style(j));
    std::vector<const FlowPoint*> curve;
    for (const FlowPoint& point : summary.points)
        if (point.point.shape == shape.label && same_value(point.point.rotation_hz, f) && has_positive_q(point))
            curve.push_back(&point);
    if (!curve.empty()) {
        const int block = data.begin(shape.label + ", f = " + number_text(f) + " Hz: D (mm), Q (g/s), error");
        for (const FlowPoint* point : curve) {
            data.row({point->point.orifice_mm, 1e3 * point->q_kg_s.mean, error_or_zero(point->q_kg_s, 1e3)});
            panel.log_sum += std::log(1e3 * point->q_kg_s.mean) - 2.5 * std::log(point->point.orifice_mm);
            ++panel.log_count;
        }
        panel.clauses.push_back(
            index_clause(block, "1:2:3",
                         std::string(curve.size() >= 2 ? "with yerrorlines" : "with yerrorbars") + " ls " + ls + " " +
                             (panel.key_drawn ? "notitle" : title_of(shape_notation(summary, shape)))));
    }
    add_orifice_fit(summary, shape, ls, curve, data, panel);
    std::vector<const ExperimentPoint*> measured;
    for (const ExperimentPoint* e : experiment_of_shape(summary, shape.label))
        if (std::abs(e->point.rotation_hz - f) <= 0.005 && e->q_g_s > 0) measured.push_back(e);
    if (!measured.empty()) {
        const int block = data.begin(shape.label + ", experiment, f = " + number_text(f) + " Hz: D, Q, error");
        for (const ExperimentPoint* e : measured) data.row({e->point.orifice_mm, e->q_g_s, e->error_g_s.value_or(0.0)});
        panel.clauses.push_back(
            index_clause(block, "1:2:3",
                         "with yerrorbars ls " + ls + " pt 6 ps 0.6 " +
                             (panel.key_drawn ? "notitle" : title_of(shape_notation(summary, shape) + " (exp.)"))));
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
bool q_of_d_panel(const CampaignSummary& summary, int k, bool semilog, const OrificeAxes& axes, const PanelGrid& grid,
                  const std::string& key, bool key_drawn, DataBlocks& data, std::string& body) {
    const int panels = static_cast<int>(summary.frequencies.size());
    const Extent &x_all = axes.x, &y_all = axes.y;
    OrificePanel panel;
    panel.f = summary.frequencies[k];
    panel.semilog = semilog;
    panel.key_drawn = key_drawn;
    for (std::size_t j = 0; j < summary.data.shapes.size(); ++j) add_shape_q_of_d(summary, j, data, panel);
    if (!semilog && panel.log_count > 0) add_reference_line(x_all, data, panel);
    body += panel_reset() + panel_label(k, "f = " + number_text(panel.f) + " Hz") +
            grid.outer_labels(k, panels, kDLabel, kFlowRateAxisLabel);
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

std::string q_of_d_caption(const CampaignSummary& summary, bool semilog, const OrificeAxes& axes) {
    std::vector<SeedMean> drawn;
    for (const FlowPoint& point : summary.points) drawn.push_back(point.q_kg_s);
    const std::string errors = " Error bars: " + error_kind_text(drawn) + "." + run_setup_text(summary);
    const std::string measured = summary.experiment.empty() ? "" : " Open symbols: experiment.";
    const std::string single =
        axes.one_orifice ? " The campaign ran one orifice (D = " + number_text(std::sqrt(axes.x.lo * axes.x.hi)) +
                               " mm): no dependence on D can be read from it, and no fit is made."
                         : "";
    if (semilog)
        return "Q against D on a logarithmic Q axis, one panel per f, one colour per shape. Dotted: the exponential "
               "fit Q = A exp(kappa D) of rods over the smaller orifices (fits table), drawn on to the largest "
               "orifice to show where Q leaves it." +
               measured + errors + single;
    return "Q against D in log-log, one panel per f, one colour per shape. Dashed: the slope D^(5/2), through "
           "the geometric mean of the panel's points; dotted: the Beverloo fit of spheres." +
           measured + errors + single;
}

// Fig. 4 (log-log) or Fig. 5 (semilog): its data blocks and script, and its height.
void q_of_d_figure(const CampaignSummary& summary, bool semilog, const OrificeAxes& axes, DataBlocks& data,
                   std::string& body, double& height) {
    const int panels = static_cast<int>(summary.frequencies.size()), columns = panel_grid_columns(panels),
              rows = panel_grid_rows(panels);
    PanelMargins margins;
    // Entries: the shapes, their experiments, the D^(5/2) line.
    int entries = static_cast<int>(summary.data.shapes.size()) + (semilog ? 0 : 1);
    for (const ShapeInfo& shape : summary.data.shapes) entries += !experiment_of_shape(summary, shape.label).empty();
    const std::string key = key_above(entries, kSingleColumnCm, margins.top_cm);
    height = grid_height(rows, 3.2, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    body = grid.layout();
    bool key_drawn = false;
    for (int k = 0; k < panels; ++k)
        if (q_of_d_panel(summary, k, semilog, axes, grid, key, key_drawn, data, body)) key_drawn = true;
    body += "unset multiplot\n";
}

}  // namespace

void add_flow_rate_vs_orifice(const CampaignSummary& summary, FigurePlan& plan) {
    const std::string log_name = "fig04_q_vs_d_loglog",
                      log_title = "Flow rate against orifice size, log-log (paper Fig. 4)";
    const std::string exp_name = "fig05_q_vs_d_semilog",
                      exp_title = "Flow rate against orifice size, semilog (paper Fig. 5)";
    if (!std::any_of(summary.points.begin(), summary.points.end(), has_positive_q)) {
        plan.skip(log_name, log_title, "no finished discharge with a stationary flow rate yet");
        plan.skip(exp_name, exp_title, "no finished discharge with a stationary flow rate yet");
        return;
    }
    const OrificeAxes axes = orifice_axes(summary);
    for (int semilog = 0; semilog < 2; ++semilog) {
        DataBlocks data;
        std::string body;
        double height = 0;
        q_of_d_figure(summary, semilog, axes, data, body, height);
        plan.add({semilog ? exp_name : log_name, semilog ? exp_title : log_title,
                  q_of_d_caption(summary, semilog, axes), kSingleColumnCm, height, data.str(), body});
    }
}

}  // namespace silo::reports
