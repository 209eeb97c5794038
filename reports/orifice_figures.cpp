// Figs. 8, 9, 10 and the supplement's Fig. S4: the orifice averages against f and the a_eff
// profiles on the axis.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "reports/figures.hpp"
#include "reports/nematic_baseline.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

constexpr const char* kFLabel = "{/:Italic f} (Hz)";

struct Quantity {
    const char* key;
    const char* label;
};

// One curve of orifice averages: error bars where every point has an error, else a plain line
// with points (a bar of zero length would claim an error that was never computed).
struct OrificeCurve {
    std::vector<std::pair<double, SeedMean>> points;
    bool with_errors() const {
        return !points.empty() && std::all_of(points.begin(), points.end(), [](const auto& p) { return p.second.error.has_value(); });
    }
};

OrificeCurve orifice_curve(const CampaignSummary& summary, const ShapeInfo& shape, double D, const std::string& key) {
    OrificeCurve c;
    for (const OrificePoint& point : summary.orifice)
        if (point.point.shape == shape.label && point.point.orifice_mm == D)
            if (const auto it = point.quantities.find(key); it != point.quantities.end())
                c.points.emplace_back(point.point.rotation_hz, it->second);
    return c;
}

// The data block and plot clause of one curve.
std::string orifice_clause(DataBlocks& data, Extent& y_extent, const OrificeCurve& curve, const std::string& comment,
                           int style, const std::string& title) {
    const int block = data.begin(comment + ": f, mean, error");
    for (const auto& [f, m] : curve.points) {
        data.row({f, m.mean, error_or_zero(m, 1)});
        y_extent.add(m.mean, error_or_zero(m, 1));
    }
    const std::string ls = std::to_string(style);
    return curve.with_errors() ? index_clause(block, "1:2:3", "with yerrorlines ls " + ls + " " + title)
                               : index_clause(block, "1:2", "with linespoints ls " + ls + " " + title);
}

// One figure of orifice averages at one D: a panel per quantity, a curve per shape.
void orifice_figure(const CampaignSummary& summary, FigurePlan& plan, double D, bool orientation,
                    const std::vector<const ShapeInfo*>& shapes) {
    static const Quantity fig8[] = {{"phi", "<φ>"}, {"v_z", "<{/:Italic v}_z> (m s^{-1})"}, {"p_k", "<{/:Italic p}_k> (Pa)"}};
    static const Quantity fig9[] = {{"O_zz", "<{/:Italic O}_{zz}>"}, {"O_rr", "<{/:Italic O}_{rr}>"},
                                    {"O_tt", "<{/:Italic O}_{θθ}>"}, {"S", "<{/:Italic S}>"}};
    const Quantity* quantities = orientation ? fig9 : fig8;
    const int count = orientation ? 4 : 3, columns = orientation ? 2 : 1, rows = orientation ? 2 : 3;
    // Fig. 8 stacks its panels on one f axis; Fig. 9 is a 2 x 2 grid.
    // Fig. 8's panel letters sit right of the panels, outside the data.
    PanelMargins margins = orientation ? PanelMargins{} : PanelMargins{1.75, 0.6, 1.1, 0.15, 1.2, 0.2};
    // Every panel of Fig. 9 has its own y label: the gap between the columns holds the right
    // column's label and tick labels clear of the left column's frame.
    if (orientation) margins.x_spacing_cm = 1.9;
    // Fig. 9's key holds "random axes (S floor)", wider than a shape's entry: gnuplot sizes every
    // column of a key by its widest entry, so three such columns overrun the figure's width.
    const std::string key = key_above(static_cast<int>(shapes.size()) + (orientation ? 1 : 0), kSingleColumnCm,
                                      margins.top_cm, orientation ? 3.9 : 2.6);
    if (orientation) margins.top_cm += 0.1;  // the panel letters sit above the panels, under the key
    const double height = grid_height(rows, orientation ? 2.9 : 2.6, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    DataBlocks data;
    std::string body = grid.layout();
    std::vector<SeedMean> drawn;
    for (int q = 0; q < count; ++q) {
        std::vector<std::string> clauses;
        Extent y;
        for (const ShapeInfo* shape : shapes) {
            const std::size_t j = static_cast<std::size_t>(shape - summary.data.shapes.data());
            const OrificeCurve curve = orifice_curve(summary, *shape, D, quantities[q].key);
            if (curve.points.empty()) continue;
            for (const auto& [f, m] : curve.points) drawn.push_back(m);
            clauses.push_back(orifice_clause(
                data, y, curve, shape->label + ", D = " + number_text(D) + " mm, <" + quantities[q].key + ">",
                line_style(j), q == 0 ? title_of(shape_notation(summary, *shape)) : "notitle"));
            if (orientation && std::string(quantities[q].key) == "S") {
                // What S reads for random axes at the grains' count in the region (its floor).
                const OrificeCurve phi = orifice_curve(summary, *shape, D, "phi");
                if (!phi.points.empty()) {
                    const int block = data.begin(shape->label + ", D = " + number_text(D) + " mm: f, S of random orientations at <phi>(f)");
                    for (const auto& [f, m] : phi.points) {
                        const double floor = random_orientation_order(m.mean, D, *shape);
                        data.row({f, floor});
                        y.add(floor);
                    }
                    clauses.push_back(index_clause(block, "1:2", "with lines ls " + std::to_string(line_style(j)) + " dt 3 lw 0.8 notitle"));
                }
            }
        }
        if (orientation && q == 0) clauses.push_back("keyentry with lines ls 7 dt 3 lw 0.8 title 'random axes (S floor)'");
        body += panel_reset() + grid.outer_labels(q, count, kFLabel, quantities[q].label);
        body += orientation ? panel_label(q, "")
                            : "set label 1 '(" + std::string(1, static_cast<char>('a' + q)) + ")' at graph 1.02,0.9 left front\n";
        if (orientation && q % 2 == 1) body += grid.ylabel(quantities[q].label);  // every panel its own quantity
        if (!orientation && q < count - 1) body += "set format x ''\n";         // stacked panels share the f axis
        body += frequency_axis(summary.frequencies) + linear_axis('y', y, 0.1, 0.1, 3);
        body += q == 0 ? key : "unset key\n";
        body += plot_or_empty(clauses, std::string("no <") + quantities[q].key + ">");
    }
    if (orientation) {
        // The paper's inset: <O_rr> in panel (a), beside the drop of <O_zz> it mirrors.
        std::vector<std::string> clauses;
        Extent y;
        for (const ShapeInfo* shape : shapes) {
            const OrificeCurve curve = orifice_curve(summary, *shape, D, "O_rr");
            if (!curve.points.empty())
                clauses.push_back(orifice_clause(
                    data, y, curve, shape->label + ", D = " + number_text(D) + " mm, <O_rr> (inset)",
                    line_style(static_cast<std::size_t>(shape - summary.data.shapes.data())), "notitle"));
        }
        if (!clauses.empty()) {
            body += panel_reset() + grid.inset(0, 0.42, 0.96, 0.5, 0.94) + "unset key\nset tics font \",5\" scale 0.4\n";
            body += "set object 1 rectangle from graph 0, graph 0 to graph 1, graph 1 behind fc rgb '#ffffff' fillstyle solid noborder\n";
            body += "set label 2 '<{/:Italic O}_{rr}>' at graph 0.95, graph 0.15 right font \",6\"\n";
            body += frequency_axis(summary.frequencies) + linear_axis('y', y, 0.1, 0.1, 2) + "set format x ''\n";
            body += "plot " + [&] {
                std::string joined;
                for (std::size_t i = 0; i < clauses.size(); ++i) joined += (i ? ", " : "") + clauses[i];
                return joined;
            }() + "\nunset object 1\n";
        }
    }
    body += "unset multiplot\n";
    const bool any_error =
        std::any_of(drawn.begin(), drawn.end(), [](const SeedMean& mean) { return mean.error.has_value(); });
    const bool any_bare = std::any_of(drawn.begin(), drawn.end(), [](const SeedMean& mean) { return !mean.error; });
    const std::string d = number_text(D), errors = any_error ? " Error bars: " + error_kind_text(drawn) + "." : "";
    const std::string bare = !any_bare ? ""
                             : any_error ? " Curves without bars have no error: one seed, and a single run's orifice averages carry none."
                                         : " No error bars: one seed, and a single run's orifice averages carry no error.";
    if (!orientation)
        plan.add({"fig08_orifice_D" + number_slug(D), "Orifice averages against f at D = " + d + " mm (paper Fig. 8)",
                  "(a) <phi>, (b) <v_z> (negative: downwards), (c) the kinetic pressure <p_k> = -Tr<sigma_k> = "
                  "<sum m v'.v' phi> >= 0, read as a granular temperature as in the paper, phi-weighted over the "
                  "cylinder of diameter D and height 1 cm on the orifice, mean over seeds; one curve per shape." +
                      errors + bare,
                  kSingleColumnCm, height, data.str(), body});
    else
        plan.add({"fig09_orientation_D" + number_slug(D), "Orientation of the rods at the orifice against f at D = " + d +
                                                              " mm (paper Fig. 9)",
                  "(a) <O_zz> with <O_rr> in the inset, as in the paper, (b) <O_rr>, (c) <O_tt>, (d) nematic order <S> "
                  "of the rods at the orifice, mean over seeds; one curve per rod shape (spheres have no axis to "
                  "order). Dotted in (d): what S reads for randomly oriented grains at the region's grain count "
                  "(phi of the orifice, kernel width d*/2): S's floor, well above the 1/3 of an infinite isotropic "
                  "sample." + errors + bare,
                  kSingleColumnCm, height, data.str(), body});
}

// The a_eff/g profiles of some shapes at one D as plot clauses (f = 0 solid, rotating dashed).
// `clauses` draw the lines (with the key's titles), `bars` the error bars of the bins that have an
// error (notitle; a bin without one has NaN there, which gnuplot skips: no bar of zero length).
struct AeffPlot {
    std::vector<std::string> clauses, bars;
    std::vector<SeedMean> errors;  // of the bins drawn, for the caption
    Extent x, y;
    int entries = 0;
};

void aeff_clauses(const CampaignSummary& summary, DataBlocks& data, AeffPlot& plot, double D, double target,
                  bool slowest, bool spheres) {
    for (std::size_t j = 0; j < summary.data.shapes.size(); ++j) {
        const ShapeInfo& shape = summary.data.shapes[j];
        if (shape.is_sphere != spheres) continue;
        const AeffCurve* rest = resting_profile(summary.aeff, shape.label, D);
        const AeffCurve* rotating = rotating_profile(summary.aeff, shape.label, D, target, slowest);
        for (const AeffCurve* c : {rest, rotating}) {
            if (!c) continue;
            const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm, f = " + number_text(c->point.rotation_hz) +
                                         " Hz: z/D, a_eff/g, error (NaN: none)");
            bool any_error = false;
            for (std::size_t i = 0; i < c->z_over_d.size(); ++i) {
                const SeedMean* e = i < c->a_error.size() ? &c->a_error[i] : nullptr;
                const double error = e && e->error ? *e->error : NAN;
                data.row({c->z_over_d[i], c->a_over_g[i], error});
                plot.x.add(c->z_over_d[i]);
                plot.y.add(c->a_over_g[i], std::isfinite(error) ? error : 0.0);
                if (e) plot.errors.push_back(*e);
                any_error = any_error || std::isfinite(error);
            }
            ++plot.entries;
            const std::string style = "ls " + std::to_string(line_style(j));
            plot.clauses.push_back(index_clause(
                block, "1:2",
                "with lines " + style + (c == rotating ? " dt 2 " : " ") +
                    title_of(shape_notation(summary, shape) + ", " + number_text(c->point.rotation_hz) + " Hz")));
            if (any_error) plot.bars.push_back(index_clause(block, "1:2:3", "with yerrorbars " + style + " pt 0 notitle"));
        }
    }
}

// The Δt of the profiles at D: the snapshot or in-run analysis intervals of the runs that
// measured them. Mixed intervals name the profiles that differ from the most common one: a
// profile from 0.5 s snapshots cannot resolve the acceleration near the orifice that 50 ms
// pairs show, and a reader must know which curve is which.
std::string aeff_interval_text(const CampaignSummary& summary, double D) {
    std::map<double, std::vector<std::string>> curves_by_dt;  // Δt -> "L/d = 3.3, 0 Hz"
    bool unknown = false;
    for (const RunData& run : summary.data.runs) {
        if (run.aeff.empty() || !same_value(run.point.orifice_mm, D)) continue;
        const auto dt = run.aeff_interval_s();
        if (!dt) {
            unknown = true;
            continue;
        }
        const std::string curve = shape_notation(summary, run.point.shape) + ", " + number_text(run.point.rotation_hz) + " Hz";
        auto& curves = curves_by_dt[*dt];
        if (std::find(curves.begin(), curves.end(), curve) == curves.end()) curves.push_back(curve);
    }
    if (curves_by_dt.empty()) return "the snapshot interval of the runs (not recorded in the tasks)";
    const auto common = std::max_element(curves_by_dt.begin(), curves_by_dt.end(), [](const auto& a, const auto& b) {
        return a.second.size() < b.second.size();
    });
    std::string text = interval_text(common->first);
    for (const auto& [dt, curves] : curves_by_dt) {
        if (dt == common->first) continue;
        std::string names;
        for (std::size_t i = 0; i < curves.size(); ++i) names += (i ? "; " : "") + curves[i];
        text += ", except " + names + ": " + interval_text(dt);
    }
    return text + (unknown ? " (and unrecorded intervals)" : "") +
           " (the runs' snapshot or in-run analysis interval; the paper's is 50 ms)";
}

void aeff_figure(const CampaignSummary& summary, FigurePlan& plan, double D, bool supplement) {
    const double target = supplement ? kFigureS4RotationHz : kFigure10RotationHz;
    DataBlocks data;
    AeffPlot rods, spheres;
    aeff_clauses(summary, data, rods, D, target, !supplement, false);
    aeff_clauses(summary, data, spheres, D, target, !supplement, true);
    std::set<double> rotating_f;
    for (const ShapeInfo& shape : summary.data.shapes)
        if (const AeffCurve* c = rotating_profile(summary.aeff, shape.label, D, target, !supplement))
            rotating_f.insert(c->point.rotation_hz);
    // The supplement's figure only where it shows another rotation than Fig. 10.
    if (supplement) {
        std::set<double> fig10_f;
        for (const ShapeInfo& shape : summary.data.shapes)
            if (const AeffCurve* c = rotating_profile(summary.aeff, shape.label, D, kFigure10RotationHz, true))
                fig10_f.insert(c->point.rotation_hz);
        if (rotating_f.empty() || rotating_f == fig10_f) return;
    }
    // As the paper: the rods in the main panel, the spheres in an inset; a campaign of one kind
    // draws it in the main panel.
    const bool inset = !rods.clauses.empty() && !spheres.clauses.empty();
    AeffPlot& main = rods.clauses.empty() ? spheres : rods;
    PanelMargins margins;
    const std::string key = key_above(main.entries + (inset ? spheres.entries : 0), kSingleColumnCm, margins.top_cm, 3.9);
    const PanelGrid grid{1, 1, kSingleColumnCm, 5.6 + margins.top_cm, margins};
    std::string body = grid.layout() + panel_reset();
    body += grid.xlabel("{/:Italic z}/{/:Italic D}") + grid.ylabel("{/:Italic a}_{eff} / {/:Italic g}");
    Extent x = main.x;
    if (inset) x.add(spheres.x.lo), x.add(spheres.x.hi);
    body += linear_axis('x', x, 0.02, 0.02, 5) + linear_axis('y', main.y, 0.06, 0.06, 4) + key;
    std::vector<std::string> all = main.clauses;
    all.insert(all.end(), main.bars.begin(), main.bars.end());
    if (inset)  // the key lists the inset's curves too
        for (const std::string& c : spheres.clauses) {
            const std::size_t at = c.find(" title ");
            all.push_back("keyentry " + c.substr(c.find("with"), at - c.find("with")) + c.substr(at));
        }
    body += plot_or_empty(all, "no profiles");
    if (inset) {
        body += panel_reset() + grid.inset(0, 0.5, 0.97, 0.2, 0.62) + "unset key\nset tics font \",5\" scale 0.4\n";
        body += "set object 1 rectangle from graph 0, graph 0 to graph 1, graph 1 behind fc rgb '#ffffff' fillstyle solid noborder\n";
        body += "set label 2 'spheres' at graph 0.95, graph 0.15 right font \",6\"\n";
        body += linear_axis('x', x, 0.02, 0.02, 3) + linear_axis('y', spheres.y, 0.1, 0.1, 2);
        std::string joined;
        for (std::size_t i = 0; i < spheres.clauses.size(); ++i) {
            std::string c = spheres.clauses[i];
            c = c.substr(0, c.find(" title ")) + " notitle";
            joined += (i ? ", " : "") + c;
        }
        for (const std::string& c : spheres.bars) joined += ", " + c;
        body += "plot " + joined + "\nunset object 1\n";
    }
    body += "unset multiplot\n";
    const std::string f_text = supplement ? "1.28 Hz where run, else the fastest rotation" : "0.32 Hz where run, else the slowest rotation";
    std::vector<SeedMean> drawn = rods.errors;
    drawn.insert(drawn.end(), spheres.errors.begin(), spheres.errors.end());
    const bool any_error =
        std::any_of(drawn.begin(), drawn.end(), [](const SeedMean& mean) { return mean.error.has_value(); });
    const std::string errors = !any_error ? " (no bars: one seed, and no run recorded block errors)"
                               : " (bars: " + error_kind_text(drawn) + ")";
    const std::string how =
        "a_eff/g: the mean change of v_z between consecutive states, Δt = " + aeff_interval_text(summary, D) +
        ", of the particles in the central cylinder of diameter D/2, weighted mean over seeds" + errors +
        ", against z/D";
    const std::string layout = inset ? "; rods in the main panel, spheres in the inset (its own a_eff range)" : "";
    if (supplement)
        plan.add({"figS4_aeff_D" + number_slug(D), "Effective acceleration on the axis, fast rotation, D = " + number_text(D) +
                                                       " mm (supplement Fig. S4)",
                  "As Fig. 10 with the rotating bottom at " + f_text + " (dashed); solid: static bottom. " + how + layout + ".",
                  kSingleColumnCm, grid.height_cm, data.str(), body});
    else
        plan.add({"fig10_aeff_D" + number_slug(D), "Effective acceleration on the axis at D = " + number_text(D) + " mm (paper Fig. 10)",
                  how + "; solid: static bottom, dashed: rotating (" + f_text + ")" + layout + ".",
                  kSingleColumnCm, grid.height_cm, data.str(), body});
}

}  // namespace

void add_orifice_averages(const CampaignSummary& summary, FigurePlan& plan) {
    std::set<double> orifices;
    for (const OrificePoint& p : summary.orifice) orifices.insert(p.point.orifice_mm);
    if (orifices.empty()) {
        plan.skip("fig08_orifice", "Orifice averages <phi>, <v_z>, <p_k> against f (paper Fig. 8)",
                  "no finished run recorded orifice averages (coarse-grained analysis)");
        plan.skip("fig09_orientation", "Orientation at the orifice <O_zz>, <O_rr>, <O_tt>, <S> against f (paper Fig. 9)",
                  "no finished run recorded orifice averages (coarse-grained analysis)");
        return;
    }
    for (double D : orifices) {
        std::vector<const ShapeInfo*> all, rods;
        for (const ShapeInfo& shape : summary.data.shapes) {
            const bool has =
                std::any_of(summary.orifice.begin(), summary.orifice.end(), [&](const OrificePoint& point) {
                    return point.point.shape == shape.label && point.point.orifice_mm == D;
                });
            if (!has) continue;
            all.push_back(&shape);
            if (!shape.is_sphere) rods.push_back(&shape);
        }
        orifice_figure(summary, plan, D, false, all);
        // An orifice only spheres ran has no Fig. 9 (their axes are not integrated): not missing.
        if (!rods.empty()) orifice_figure(summary, plan, D, true, rods);
    }
    if (std::none_of(summary.orifice.begin(), summary.orifice.end(), [&](const OrificePoint& point) {
            const ShapeInfo* shape = summary.data.shape(point.point.shape);
            return shape && !shape->is_sphere;
        }))
        plan.skip("fig09_orientation", "Orientation of the rods at the orifice (paper Fig. 9)",
                  "no rod has orifice averages (spheres have no axis to order)");
}

void add_acceleration_profiles(const CampaignSummary& summary, FigurePlan& plan) {
    std::set<double> orifices;
    for (const AeffCurve& c : summary.aeff) orifices.insert(c.point.orifice_mm);
    if (orifices.empty())
        return plan.skip("fig10_aeff", "Effective acceleration a_eff/g against z/D (paper Fig. 10)",
                         "no finished run recorded an a_eff profile");
    for (double D : orifices) {
        aeff_figure(summary, plan, D, false);
        aeff_figure(summary, plan, D, true);
    }
}

}  // namespace silo::reports
