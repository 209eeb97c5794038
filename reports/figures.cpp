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


}  // namespace

// ------------------------------------------------------------------------------------------------


void add_flow_rate_vs_frequency(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig02_q_vs_f", title = "Flow rate against rotation frequency (paper Fig. 2)";
    if (s.data.shapes.empty()) return plan.skip(name, title, "the campaign has no discharge tasks");
    const bool any = std::any_of(s.points.begin(), s.points.end(), [](const FlowPoint& p) { return p.q_kg_s.valid(); });
    if (!any) return plan.skip(name, title, "no finished discharge with a stationary flow rate yet");

    // One colour per D across all panels, so that one key serves the figure.
    std::map<double, int> style_of_d;
    for (double D : s.orifices) style_of_d[D] = line_style(style_of_d.size());
    std::set<double> drawn_d;
    for (const FlowPoint& p : s.points)
        if (p.q_kg_s.valid()) drawn_d.insert(p.point.orifice_mm);

    DataBlocks data;
    const int panels = static_cast<int>(s.data.shapes.size()), columns = columns_for(panels), rows = rows_for(panels);
    PanelMargins margins;
    const std::string key = key_above(static_cast<int>(drawn_d.size()) + (s.experiment.empty() ? 0 : 1), kSingleColumnCm, margins.top_cm);
    const double height = grid_height(rows, 3.4, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool key_drawn = false;
    for (int k = 0; k < panels; ++k) {
        const ShapeInfo& shape = s.data.shapes[k];
        std::vector<std::string> clauses;
        Extent y;
        std::set<double> in_panel;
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
            clauses.push_back(index_clause(block, "1:2:3", "with yerrorlines ls " + std::to_string(style_of_d[D]) + " " +
                                                               (key_drawn ? "notitle" : title_of("D = " + number_text(D) + " mm"))));
        }
        if (clauses.empty()) {
            body += panel_reset() + panel_label(k, shape_notation(s, shape)) + plot_or_empty({}, "no finished runs");
            continue;
        }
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
            for (const auto& [d_sim, st] : style_of_d)
                if (std::abs(d_sim - D) <= 0.5) style = st;
            clauses.push_back(index_clause(block, "1:2:3", "with yerrorbars ls " + std::to_string(style) + " pt 6 ps 0.6 " +
                                                               (first_experiment ? title_of("experiment") : "notitle")));
            first_experiment = false;
        }
        if (!key_drawn)  // entries for orifices this panel lacks, so the one key lists them all
            for (double D : drawn_d)
                if (!in_panel.count(D))
                    clauses.push_back("keyentry with yerrorlines ls " + std::to_string(style_of_d[D]) + " " +
                                      title_of("D = " + number_text(D) + " mm"));
        body += panel_reset() + panel_label(k, shape_notation(s, shape)) + grid.outer_labels(k, panels, kFLabel, kQLabel);
        body += frequency_axis(s.frequencies) + linear_axis('y', y, 0.06, 0.08);
        body += key_drawn ? "unset key\n" : key;
        body += plot_or_empty(clauses, "no finished runs");
        key_drawn = true;
    }
    body += "unset multiplot\n";
    std::vector<SeedMean> drawn;
    for (const FlowPoint& p : s.points) drawn.push_back(p.q_kg_s);
    std::string orifices;
    for (double D : drawn_d) orifices += (orifices.empty() ? "" : ", ") + number_text(D);
    plan.add({name, title,
              "Q (mean over seeds) against the bottom's rotation frequency f; one panel per shape (L/d), one colour per "
              "orifice diameter D (" + orifices + " mm; key above). Error bars: " + error_kind_text(drawn) +
              ". Each panel has its own Q range (a tick step of a few g/s is not a large change)." + run_setup_text(s) +
                  std::string(s.experiment.empty() ? "" : " Open symbols: experiment (--experiment)."),
              kSingleColumnCm, height, data.str(), body});
}

// ------------------------------------------------------------------------------------------------

void add_drop_and_rise(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig03_drop_rise", title = "Drop and rise of Q(f) against L/d (paper Fig. 3)";
    if (s.curves.empty()) return plan.skip(name, title, "no (shape, D) has Q at f = 0 and at another frequency yet");

    DataBlocks data;
    // Fixed D/d*: the interpolated ratios; fixed D: orifices that two or more shapes share.
    std::map<double, std::vector<const RatioAtRelativeOrifice*>> by_relative;
    for (const RatioAtRelativeOrifice& r : s.relative) by_relative[r.d_over_dstar].push_back(&r);
    std::map<double, std::vector<const DropRise*>> by_orifice;
    for (const DropRise& c : s.curves) by_orifice[c.orifice_mm].push_back(&c);
    for (auto it = by_orifice.begin(); it != by_orifice.end();) it = it->second.size() < 2 ? by_orifice.erase(it) : std::next(it);
    if (by_relative.empty() && by_orifice.empty())  // a single shape: its own orifices
        for (const DropRise& c : s.curves) by_orifice[c.orifice_mm].push_back(&c);

    struct Series {
        int block;
        std::string title;
        bool dashed;
        int style;
        std::size_t points;
    };
    std::vector<Series> series;
    Extent x, drop, rise;
    int style = 0;
    const auto add_row = [&](double aspect, const SeedMean& d, const SeedMean& r) {
        data.row({aspect, d.mean, error_or_zero(d, 1), r.mean, error_or_zero(r, 1)});
        x.add(aspect);
        drop.add(d.mean, error_or_zero(d, 1));
        rise.add(r.mean, error_or_zero(r, 1));
    };
    for (const auto& [ratio, list] : by_relative) {
        const int block = data.begin("fixed D/d* = " + number_text(ratio) + ": L/d, Qmin/Q0, error, Qtop/Qmin, error");
        for (const RatioAtRelativeOrifice* r : list) add_row(r->aspect_ratio, r->drop, r->rise);
        series.push_back({block, "D/d* = " + number_text(ratio), false, line_style(style++), list.size()});
    }
    for (const auto& [D, list] : by_orifice) {
        const int block = data.begin("fixed D = " + number_text(D) + " mm: L/d, Qmin/Q0, error, Qtop/Qmin, error");
        for (const DropRise* c : list) {
            const ShapeInfo* shape = s.data.shape(c->shape);
            add_row(shape ? shape->aspect_ratio : 0.0, c->drop, c->rise);
        }
        series.push_back({block, "D = " + number_text(D) + " mm", true, line_style(style++), list.size()});
    }
    double f_top = 0;
    for (const DropRise& c : s.curves) f_top = std::max(f_top, c.f_top);

    PanelMargins margins{1.75, 0.3, 1.1, 0.45, 1.2, 0.85};
    const std::string key = key_above(static_cast<int>(series.size()), kSingleColumnCm, margins.top_cm);
    const double height = grid_height(2, 3.2, margins);
    const PanelGrid grid{2, 1, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool few_points = false;
    for (int panel = 0; panel < 2; ++panel) {
        std::vector<std::string> clauses;
        for (const Series& ser : series) {
            const std::string columns = panel == 0 ? "1:2:3" : "1:4:5", ls = std::to_string(ser.style);
            // Solid error bars always; a line (dashed at fixed D) only through three or more
            // points: two points joined would suggest a trend that two points cannot show.
            if (ser.points >= 3)
                clauses.push_back(index_clause(ser.block, panel == 0 ? "1:2" : "1:4",
                                               "with lines ls " + ls + (ser.dashed ? " dt 2" : "") + " notitle"));
            else few_points = true;
            clauses.push_back(index_clause(ser.block, columns, "with yerrorbars ls " + ls + " " +
                                                                   (panel == 0 ? title_of(ser.title) : "notitle")));
        }
        body += panel_reset() + panel_label(panel, panel == 0 ? "drop" : "rise");
        if (panel == 1) body += grid.xlabel("{/:Italic L}/{/:Italic d}");
        body += grid.ylabel(panel == 0 ? "{/:Italic Q}_{min} / {/:Italic Q}_0"
                                       : "{/:Italic Q}_{" + number_text(f_top) + " Hz} / {/:Italic Q}_{min}");
        body += linear_axis('x', x, 0.08, 0.08, 4) + linear_axis('y', panel == 0 ? drop : rise, 0.1, 0.1, 4);
        body += panel == 0 ? key : "unset key\n";
        body += plot_or_empty(clauses, "no data");
    }
    body += "unset multiplot\n";
    std::vector<SeedMean> ratios;
    for (const DropRise& c : s.curves) ratios.push_back(c.drop), ratios.push_back(c.rise);
    std::string caption = "(a) Q_min / Q(f = 0) and (b) Q(f_top) / Q_min against L/d; Q_min is the smallest mean Q over "
                          "f, f_top = " + number_text(f_top) + " Hz. Lines: fixed D/d* (linearly interpolated in D/d* "
                          "between the campaign's orifices); dashed: fixed D. Error bars: propagated from Q's errors; " +
                          error_kind_text(ratios) + ".";
    if (by_relative.empty())
        caption += " No fixed-D/d* series: it needs, for two shapes, orifices on both sides of a whole D/d*.";
    if (few_points) caption += " A series of fewer than three L/d is drawn as points without a line.";
    plan.add({name, title, caption, kSingleColumnCm, height, data.str(), body});
}

// ------------------------------------------------------------------------------------------------

void add_flow_rate_vs_orifice(const CampaignSummary& s, FigurePlan& plan) {
    const std::string log_name = "fig04_q_vs_d_loglog", log_title = "Flow rate against orifice size, log-log (paper Fig. 4)";
    const std::string exp_name = "fig05_q_vs_d_semilog", exp_title = "Flow rate against orifice size, semilog (paper Fig. 5)";
    const bool any = std::any_of(s.points.begin(), s.points.end(), [](const FlowPoint& p) { return p.q_kg_s.valid() && p.q_kg_s.mean > 0; });
    if (!any) {
        plan.skip(log_name, log_title, "no finished discharge with a stationary flow rate yet");
        plan.skip(exp_name, exp_title, "no finished discharge with a stationary flow rate yet");
        return;
    }
    // The same axes in every panel, so that panels compare at a glance.
    Extent x_all, y_all;
    for (const FlowPoint& p : s.points)
        if (p.q_kg_s.valid() && p.q_kg_s.mean > 0) {
            x_all.add(p.point.orifice_mm);
            // The error bars inside the panel, where the log axis allows (a bar reaching 0 does not).
            const double e = error_or_zero(p.q_kg_s, 1e3), q = 1e3 * p.q_kg_s.mean;
            y_all.add(q, e < q ? e : 0.0);
        }
    for (const ExperimentPoint& e : s.experiment)
        if (e.q_g_s > 0) x_all.add(e.point.orifice_mm), y_all.add(e.q_g_s);
    // A campaign of one orifice (or a narrow range) still gets a readable D axis, and the
    // D^(5/2) line a visible length: at least a factor of two in D.
    const bool one_orifice = x_all.hi < 1.05 * x_all.lo;
    if (x_all.hi < 2 * x_all.lo) {
        const double centre = std::sqrt(x_all.lo * x_all.hi), half = std::sqrt(2.0);
        x_all.add(centre / half), x_all.add(centre * half);
    }

    for (int semilog = 0; semilog < 2; ++semilog) {
        DataBlocks data;
        const int panels = static_cast<int>(s.frequencies.size()), columns = columns_for(panels), rows = rows_for(panels);
        PanelMargins margins;
        // Entries: the shapes, their experiments, the D^(5/2) line.
        int entries = static_cast<int>(s.data.shapes.size()) + (semilog ? 0 : 1);
        for (const ShapeInfo& shape : s.data.shapes) entries += !experiment_for(s, shape.label).empty();
        const std::string key = key_above(entries, kSingleColumnCm, margins.top_cm);
        const double height = grid_height(rows, 3.2, margins);
        const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
        std::string body = grid.layout();
        bool key_drawn = false;
        for (int k = 0; k < panels; ++k) {
            const double f = s.frequencies[k];
            std::vector<std::string> clauses;
            double log_sum = 0;
            int log_count = 0;
            for (std::size_t j = 0; j < s.data.shapes.size(); ++j) {
                const ShapeInfo& shape = s.data.shapes[j];
                const std::string ls = std::to_string(line_style(j));
                std::vector<const FlowPoint*> curve;
                for (const FlowPoint& p : s.points)
                    if (p.point.shape == shape.label && same_value(p.point.rotation_hz, f) && p.q_kg_s.valid() && p.q_kg_s.mean > 0)
                        curve.push_back(&p);
                if (!curve.empty()) {
                    const int block = data.begin(shape.label + ", f = " + number_text(f) + " Hz: D (mm), Q (g/s), error");
                    for (const FlowPoint* p : curve) {
                        data.row({p->point.orifice_mm, 1e3 * p->q_kg_s.mean, error_or_zero(p->q_kg_s, 1e3)});
                        log_sum += std::log(1e3 * p->q_kg_s.mean) - 2.5 * std::log(p->point.orifice_mm);
                        ++log_count;
                    }
                    clauses.push_back(index_clause(block, "1:2:3", std::string(curve.size() >= 2 ? "with yerrorlines" : "with yerrorbars") +
                                                                       " ls " + ls + " " + (key_drawn ? "notitle" : title_of(shape_notation(s, shape)))));
                }
                // The shape's fit: Beverloo for spheres (log-log), the exponential for rods (semilog).
                if (const ShapeFits* fits = s.fit(shape.label, f)) {
                    const FitResult& fit = semilog ? fits->exponential : fits->beverloo;
                    if (fit.ok) {
                        const int fit_block = data.begin(shape.label + ", f = " + number_text(f) + " Hz: " + fit.model + " fit, D (mm), Q (g/s)");
                        const double rho_b = s.options.bulk_packing_fraction * shape.density;
                        for (int i = 0; i <= 40; ++i) {
                            const double t = i / 40.0;
                            if (semilog) {
                                const double D = fit.x_min + (fit.x_max - fit.x_min) * t;  // mm
                                data.row({D, evaluate_exponential(fit, D)});
                            } else {
                                const double D = fit.x_min + (fit.x_max - fit.x_min) * t;  // m
                                data.row({1e3 * D, 1e3 * evaluate_beverloo(fit, D, 1e-3 * shape.d_mm, rho_b, s.options.gravity)});
                            }
                        }
                        clauses.push_back(index_clause(fit_block, "1:2", "with lines ls " + ls + " lw 0.8 dt 3 notitle"));
                    }
                }
                std::vector<const ExperimentPoint*> measured;
                for (const ExperimentPoint* e : experiment_for(s, shape.label))
                    if (std::abs(e->point.rotation_hz - f) <= 0.005 && e->q_g_s > 0) measured.push_back(e);
                if (!measured.empty()) {
                    const int block = data.begin(shape.label + ", experiment, f = " + number_text(f) + " Hz: D, Q, error");
                    for (const ExperimentPoint* e : measured) data.row({e->point.orifice_mm, e->q_g_s, e->error_g_s.value_or(0.0)});
                    clauses.push_back(index_clause(block, "1:2:3", "with yerrorbars ls " + ls + " pt 6 ps 0.6 " +
                                                                       (key_drawn ? "notitle" : title_of(shape_notation(s, shape) + " (exp.)"))));
                }
            }
            if (!semilog && log_count > 0) {
                // D^(5/2) through the geometric mean of the panel's points.
                const double a = std::exp(log_sum / log_count);
                const int block = data.begin("f = " + number_text(f) + " Hz: reference line Q = A D^(5/2)");
                // Many points: gnuplot leaves out a segment whose two ends both lie outside the panel.
                for (int i = 0; i <= 40; ++i) {
                    const double D = x_all.lo * std::pow(x_all.hi / x_all.lo, i / 40.0);
                    data.row({D, a * std::pow(D, 2.5)});
                }
                clauses.push_back(index_clause(block, "1:2", std::string("with lines ls 100 ") +
                                                                 (key_drawn ? "notitle" : "title '{/:Italic D}^{5/2}'")));
            }
            body += panel_reset() + panel_label(k, "f = " + number_text(f) + " Hz") + grid.outer_labels(k, panels, kDLabel, kQLabel);
            if (semilog) body += linear_axis('x', x_all, 0.05, 0.05, 4) + log_axis('y', y_all, 0.05);
            else body += log_axis('x', x_all) + log_orifice_tics(x_all.lo, x_all.hi) + log_axis('y', y_all, 0.05);
            // Round Q values on a log axis spanning less than a decade (gnuplot's own show one).
            if (!y_all.empty() && y_all.hi < 10 * y_all.lo) body += log_orifice_tics(y_all.lo, y_all.hi, 'y');
            body += key_drawn ? "unset key\n" : key;
            body += plot_or_empty(clauses, "no data at this f");
            if (!clauses.empty()) key_drawn = true;
        }
        body += "unset multiplot\n";
        std::vector<SeedMean> drawn;
        for (const FlowPoint& p : s.points) drawn.push_back(p.q_kg_s);
        const std::string errors = " Error bars: " + error_kind_text(drawn) + "." + run_setup_text(s);
        const std::string measured = s.experiment.empty() ? "" : " Open symbols: experiment.";
        const std::string single = one_orifice ? " The campaign ran one orifice (D = " + number_text(std::sqrt(x_all.lo * x_all.hi)) +
                                                     " mm): no dependence on D can be read from it, and no fit is made."
                                               : "";
        if (semilog)
            plan.add({exp_name, exp_title,
                      "Q against D on a logarithmic Q axis, one panel per f, one colour per shape. Dotted: the exponential "
                      "fit Q = A exp(kappa D) of rods over the smaller orifices (fits table)." + measured + errors + single,
                      kSingleColumnCm, height, data.str(), body});
        else
            plan.add({log_name, log_title,
                      "Q against D in log-log, one panel per f, one colour per shape. Dashed: the slope D^(5/2), through "
                      "the geometric mean of the panel's points; dotted: the Beverloo fit of spheres." + measured + errors + single,
                      kSingleColumnCm, height, data.str(), body});
    }
}

}  // namespace silo::reports
