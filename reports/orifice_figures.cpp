// Figs. 8, 9, 10 and the supplement's Fig. S4: the orifice averages against f and the a_eff
// profiles on the axis.
#include <algorithm>
#include <cmath>
#include <set>

#include "reports/figures.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

constexpr const char* kFLabel = "{/:Italic f} (Hz)";

struct Quantity {
    const char* key;
    const char* label;
};

// One figure of orifice averages at one D: a panel per quantity, a curve per shape.
void orifice_figure(const CampaignSummary& s, FigurePlan& plan, double D, bool orientation,
                    const std::vector<const ShapeInfo*>& shapes) {
    static const Quantity fig8[] = {{"phi", "<φ>"}, {"v_z", "<{/:Italic v}_z> (m s^{-1})"}, {"p_k", "<{/:Italic p}_k> (Pa)"}};
    static const Quantity fig9[] = {{"O_zz", "<{/:Italic O}_{zz}>"}, {"O_rr", "<{/:Italic O}_{rr}>"},
                                    {"O_tt", "<{/:Italic O}_{θθ}>"}, {"S", "<{/:Italic S}>"}};
    const Quantity* quantities = orientation ? fig9 : fig8;
    const int count = orientation ? 4 : 3, columns = orientation ? 2 : 1, rows = orientation ? 2 : 3;
    // Fig. 8 stacks its panels on one f axis; Fig. 9 is a 2 x 2 grid.
    // Fig. 8's panel letters sit right of the panels, outside the data.
    PanelMargins margins = orientation ? PanelMargins{} : PanelMargins{1.75, 0.6, 1.1, 0.15, 1.2, 0.2};
    const std::string key = key_above(static_cast<int>(shapes.size()), kSingleColumnCm, margins.top_cm);
    if (orientation) margins.top_cm += 0.1;  // the panel letters sit above the panels, under the key
    const double height = grid_height(rows, orientation ? 2.9 : 2.6, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    DataBlocks data;
    std::string body = grid.layout();
    for (int q = 0; q < count; ++q) {
        std::vector<std::string> clauses;
        Extent y;
        for (const ShapeInfo* shape : shapes) {
            const std::size_t j = static_cast<std::size_t>(shape - s.data.shapes.data());
            std::vector<std::pair<double, SeedMean>> curve;
            for (const OrificePoint& p : s.orifice)
                if (p.point.shape == shape->label && p.point.orifice_mm == D)
                    if (const auto it = p.quantities.find(quantities[q].key); it != p.quantities.end())
                        curve.emplace_back(p.point.rotation_hz, it->second);
            if (curve.empty()) continue;
            const int block = data.begin(shape->label + ", D = " + number_text(D) + " mm, <" + quantities[q].key + ">: f, mean, error");
            for (const auto& [f, m] : curve) {
                data.row({f, m.mean, error_or_zero(m, 1)});
                y.add(m.mean, error_or_zero(m, 1));
            }
            clauses.push_back(index_clause(block, "1:2:3", "with yerrorlines ls " + std::to_string(line_style(j)) + " " +
                                                               (q == 0 ? title_of(shape->label) : "notitle")));
        }
        body += panel_reset() + grid.outer_labels(q, count, kFLabel, quantities[q].label);
        body += orientation ? panel_label(q, "")
                            : "set label 1 '(" + std::string(1, static_cast<char>('a' + q)) + ")' at graph 1.02,0.9 left front\n";
        if (orientation && q % 2 == 1) body += grid.ylabel(quantities[q].label);  // every panel its own quantity
        if (!orientation && q < count - 1) body += "set format x ''\n";         // stacked panels share the f axis
        body += frequency_axis(s.frequencies) + linear_axis('y', y, 0.1, 0.1, 3);
        body += q == 0 ? key : "unset key\n";
        body += plot_or_empty(clauses, std::string("no <") + quantities[q].key + ">");
    }
    body += "unset multiplot\n";
    const std::string d = number_text(D);
    if (!orientation)
        plan.add({"fig08_orifice_D" + number_slug(D), "Orifice averages against f at D = " + d + " mm (paper Fig. 8)",
                  "(a) <phi>, (b) <v_z> (negative: downwards), (c) the kinetic pressure <p_k> = -Tr<sigma_k> = "
                  "<sum m v'.v' phi> >= 0, read as a granular temperature as in the paper, phi-weighted over the "
                  "cylinder of diameter D and height 1 cm on the orifice, mean over seeds with standard errors; one "
                  "curve per shape.",
                  kSingleColumnCm, height, data.str(), body});
    else
        plan.add({"fig09_orientation_D" + number_slug(D), "Orientation of the rods at the orifice against f at D = " + d +
                                                              " mm (paper Fig. 9)",
                  "(a) <O_zz>, (b) <O_rr>, (c) <O_tt>, (d) nematic order <S> of the rods at the orifice, mean over "
                  "seeds; one curve per rod shape (spheres have no axis to order).",
                  kSingleColumnCm, height, data.str(), body});
}

void aeff_figure(const CampaignSummary& s, FigurePlan& plan, double D, bool supplement) {
    const double target = supplement ? kFigureS4RotationHz : kFigure10RotationHz;
    DataBlocks data;
    std::vector<std::string> clauses;
    Extent x, y;
    int entries = 0;
    std::set<double> rotating_f;
    for (std::size_t j = 0; j < s.data.shapes.size(); ++j) {
        const ShapeInfo& shape = s.data.shapes[j];
        const AeffCurve* rest = resting_profile(s.aeff, shape.label, D);
        const AeffCurve* rotating = rotating_profile(s.aeff, shape.label, D, target, !supplement);
        if (rotating) rotating_f.insert(rotating->point.rotation_hz);
        for (const AeffCurve* c : {rest, rotating}) {
            if (!c) continue;
            const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm, f = " + number_text(c->point.rotation_hz) +
                                         " Hz: z/D, a_eff/g");
            for (std::size_t i = 0; i < c->z_over_d.size(); ++i) {
                data.row({c->z_over_d[i], c->a_over_g[i]});
                x.add(c->z_over_d[i]);
                y.add(c->a_over_g[i]);
            }
            ++entries;
            clauses.push_back(index_clause(block, "1:2", "with lines ls " + std::to_string(line_style(j)) +
                                                             (c == rotating ? " dt 2 " : " ") +
                                                             title_of(shape.label + ", " + number_text(c->point.rotation_hz) + " Hz")));
        }
    }
    // The supplement's figure only where it shows another rotation than Fig. 10.
    if (supplement) {
        std::set<double> fig10_f;
        for (const ShapeInfo& shape : s.data.shapes)
            if (const AeffCurve* c = rotating_profile(s.aeff, shape.label, D, kFigure10RotationHz, true)) fig10_f.insert(c->point.rotation_hz);
        if (rotating_f.empty() || rotating_f == fig10_f) return;
    }
    PanelMargins margins;
    const std::string key = key_above(entries, kSingleColumnCm, margins.top_cm);
    const PanelGrid grid{1, 1, kSingleColumnCm, 5.6 + margins.top_cm, margins};
    std::string body = grid.layout() + panel_reset();
    body += grid.xlabel("{/:Italic z}/{/:Italic D}") + grid.ylabel("{/:Italic a}_{eff} / {/:Italic g}");
    body += linear_axis('x', x, 0.02, 0.02, 5) + linear_axis('y', y, 0.06, 0.06, 4) + key;
    body += plot_or_empty(clauses, "no profiles") + "unset multiplot\n";
    const std::string f_text = supplement ? "1.28 Hz where run, else the fastest rotation" : "0.32 Hz where run, else the slowest rotation";
    if (supplement)
        plan.add({"figS4_aeff_D" + number_slug(D), "Effective acceleration on the axis, fast rotation, D = " + number_text(D) +
                                                       " mm (supplement Fig. S4)",
                  "As Fig. 10 with the rotating bottom at " + f_text + " (dashed); solid: static bottom.",
                  kSingleColumnCm, grid.height_cm, data.str(), body});
    else
        plan.add({"fig10_aeff_D" + number_slug(D), "Effective acceleration on the axis at D = " + number_text(D) + " mm (paper Fig. 10)",
                  "a_eff/g (mean change of v_z over 50 ms of the particles in the central cylinder of diameter D/2, "
                  "over seeds) against z/D; solid: static bottom, dashed: rotating (" + f_text + ").",
                  kSingleColumnCm, grid.height_cm, data.str(), body});
}

}  // namespace

void add_orifice_averages(const CampaignSummary& s, FigurePlan& plan) {
    std::set<double> orifices;
    for (const OrificePoint& p : s.orifice) orifices.insert(p.point.orifice_mm);
    if (orifices.empty()) {
        plan.skip("fig08_orifice", "Orifice averages <phi>, <v_z>, <p_k> against f (paper Fig. 8)",
                  "no finished run recorded orifice averages (coarse-grained analysis)");
        plan.skip("fig09_orientation", "Orientation at the orifice <O_zz>, <O_rr>, <O_tt>, <S> against f (paper Fig. 9)",
                  "no finished run recorded orifice averages (coarse-grained analysis)");
        return;
    }
    for (double D : orifices) {
        std::vector<const ShapeInfo*> all, rods;
        for (const ShapeInfo& shape : s.data.shapes) {
            const bool has = std::any_of(s.orifice.begin(), s.orifice.end(),
                                         [&](const OrificePoint& p) { return p.point.shape == shape.label && p.point.orifice_mm == D; });
            if (!has) continue;
            all.push_back(&shape);
            if (!shape.is_sphere) rods.push_back(&shape);
        }
        orifice_figure(s, plan, D, false, all);
        // An orifice only spheres ran has no Fig. 9 (their axes are not integrated): not missing.
        if (!rods.empty()) orifice_figure(s, plan, D, true, rods);
    }
    if (std::none_of(s.orifice.begin(), s.orifice.end(), [&](const OrificePoint& p) {
            const ShapeInfo* shape = s.data.shape(p.point.shape);
            return shape && !shape->is_sphere;
        }))
        plan.skip("fig09_orientation", "Orientation of the rods at the orifice (paper Fig. 9)",
                  "no rod has orifice averages (spheres have no axis to order)");
}

void add_acceleration_profiles(const CampaignSummary& s, FigurePlan& plan) {
    std::set<double> orifices;
    for (const AeffCurve& c : s.aeff) orifices.insert(c.point.orifice_mm);
    if (orifices.empty())
        return plan.skip("fig10_aeff", "Effective acceleration a_eff/g against z/D (paper Fig. 10)",
                         "no finished run recorded an a_eff profile");
    for (double D : orifices) {
        aeff_figure(s, plan, D, false);
        aeff_figure(s, plan, D, true);
    }
}

}  // namespace silo::reports
