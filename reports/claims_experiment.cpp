// The experiment's statements (K. To, Y.-K. Mo, T. Pongó, T. Börzsönyi, PRE 103, 062905 (2021),
// arXiv:2106.13640), checked against the campaign: the simulation paper reports that its
// discharges agree with these observations, so a reproduction is judged on them too.
#include <algorithm>

#include "reports/claim_rules.hpp"

namespace silo::reports::claim_rules {

namespace {

// Rod curves whose f = 0 point flows continuously (the experiment's continuous regime), with
// the mean Q over their rotating frequencies and its spread.
struct ContinuousCurve {
    const DropRise* curve;
    double q0, mean_rotating, lowest, highest;
};
std::vector<ContinuousCurve> continuous_rod_curves(const Context& c) {
    std::vector<ContinuousCurve> out;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_rod(d.shape)) continue;
        const FlowPoint* rest = c.s.point(d.shape, d.orifice_mm, 0.0);
        if (!rest || !rest->q_kg_s.valid() || 2 * rest->continuous <= rest->finished) continue;
        double sum = 0, lo = INFINITY, hi = 0;
        int n = 0;
        for (const FlowPoint& p : c.s.points)
            if (p.point.shape == d.shape && same_value(p.point.orifice_mm, d.orifice_mm) && p.point.rotation_hz > 0 && p.q_kg_s.valid()) {
                sum += p.q_kg_s.mean, ++n;
                lo = std::min(lo, p.q_kg_s.mean), hi = std::max(hi, p.q_kg_s.mean);
            }
        if (n > 0) out.push_back({&d, rest->q_kg_s.mean, sum / n, lo, hi});
    }
    return out;
}

Judgement rotation_halves_rod_flow(const Context& c) {
    const double value = c.number("value", 0.5);
    Judgement j;
    j.rule = "rod curves whose f = 0 runs flow continuously (most seeds): agrees if for more than half of them the "
             "mean Q over the rotating frequencies is below " + fixed(1 - value, 2) + " Q(0), i.e. a drop of more "
             "than " + percent(value);
    Vote vote;
    for (const ContinuousCurve& k : continuous_rod_curves(c)) {
        const double drop = 1 - k.mean_rotating / k.q0;
        vote.add(drop > value, k.curve->shape + ", D = " + g4(k.curve->orifice_mm) + ": " + percent(drop));
    }
    return vote.judge(j, "no rod curve flowing continuously at f = 0 with rotating runs");
}

Judgement rate_hardly_depends_on_rotation(const Context& c) {
    const double tol = c.number("tolerance", 0.25);
    Judgement j;
    j.rule = "the same curves with two or more rotating frequencies: agrees if for more than half of them the "
             "largest rotating Q exceeds the smallest by at most " + percent(tol);
    Vote vote;
    for (const ContinuousCurve& k : continuous_rod_curves(c)) {
        if (!(k.highest > k.lowest)) continue;  // a single rotating f: nothing to compare
        const double spread = k.highest / k.lowest - 1;
        vote.add(spread <= tol, k.curve->shape + ", D = " + g4(k.curve->orifice_mm) + ": " + percent(spread));
    }
    return vote.judge(j, "no continuously flowing rod curve with two rotating frequencies");
}

Judgement exponential_below_3(const Context& c) {
    const double limit = c.number("value", 3.0), tol = c.number("tolerance", 0.1);
    Judgement j;
    j.rule = "rods, each shape and f with three or more orifices at D/d* <= " + g4(limit + 0.5) + ": Q = A exp(kappa D) "
             "fitted there; agrees if more than half of the fits converge with an rms relative residual of at most " +
             percent(tol);
    Vote vote;
    for (const ShapeInfo& shape : c.s.data.shapes) {
        if (shape.is_sphere) continue;
        std::map<double, DataSeries> by_f;
        for (const FlowPoint& p : c.s.points)
            if (p.point.shape == shape.label && p.q_kg_s.valid() && p.q_kg_s.mean > 0 && p.point.orifice_mm / shape.d_star_mm <= limit + 0.5) {
                by_f[p.point.rotation_hz].x.push_back(p.point.orifice_mm);
                by_f[p.point.rotation_hz].y.push_back(1e3 * p.q_kg_s.mean);
            }
        for (const auto& [f, series] : by_f) {
            if (series.x.size() < 3) continue;
            const FitResult fit = fit_exponential(series);
            vote.add(fit.ok && fit.rms_relative_residual <= tol,
                     shape.label + ", " + g4(f) + " Hz: " +
                         (fit.ok ? "kappa " + fixed(fit.parameters[1].value, 3) + " /mm, rms " + percent(fit.rms_relative_residual)
                                 : "no fit"));
        }
    }
    return vote.judge(j, "no rod with three orifices at D/d* <= " + g4(limit + 0.5));
}

Judgement bottom_alignment(const Context& c) {
    const double value = c.number("value", 15.0), tol = c.number("tolerance", 10.0);
    Judgement j;
    j.rule = "theta: in-plane angle between the axis of a rod touching the rotating bottom (outside the orifice, tilt "
             "below 30 degrees) and the bottom's motion, in [0, 90] degrees (45 for random orientation), from the run "
             "files' snapshots in the stationary window; agrees if the mean over the rotating rod runs is within " +
             g4(tol) + " degrees of " + g4(value);
    double sum = 0;
    int n = 0;
    for (const BottomAngle& b : c.fields.bottom_angles) {
        if (b.rods == 0) continue;
        sum += b.mean_deg, ++n;
        list_item(j.value, b.point.shape + ", D = " + g4(b.point.orifice_mm) + ", " + g4(b.point.rotation_hz) + " Hz: " +
                               fixed(b.mean_deg, 1) + " ± " + fixed(b.stderr_deg, 1) + " deg (" + std::to_string(b.rods) + " rods)");
    }
    if (n == 0) return j.value = "needs run files of rotating rod runs (artifact 'run_file')", j;
    const double mean = sum / n;
    j.value = "mean " + fixed(mean, 1) + " deg; " + j.value;
    j.verdict = std::abs(mean - value) <= tol ? Verdict::agrees : Verdict::disagrees;
    return j;
}

}  // namespace

void add_experiment_rules(std::map<std::string, Rule>& t) {
    t["exp_rotation_lowers_rod_flow_by_half"] = rotation_halves_rod_flow;
    t["exp_rate_hardly_depends_on_rotation"] = rate_hardly_depends_on_rotation;
    t["exp_exponential_below_3_d"] = exponential_below_3;
    t["exp_bottom_alignment_15_deg"] = bottom_alignment;
}

}  // namespace silo::reports::claim_rules
