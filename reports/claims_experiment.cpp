// The experiment's statements (K. To, Y.-K. Mo, T. Pongó, T. Börzsönyi, PRE 103, 062905 (2021),
// arXiv:2106.13640), checked against the campaign: the simulation paper reports that its
// discharges agree with these observations, so a reproduction is judged on them too.
#include <algorithm>

#include "reports/claim_rules.hpp"

namespace silo::reports::claim_rules {

namespace {

// Rod curves whose f = 0 point flows continuously (the experiment's continuous regime), with
// the mean Q over their rotating frequencies and its extremes, each with its error.
struct ContinuousCurve {
    const DropRise* curve;
    Measured q0, mean_rotating, lowest, highest;
    int rotating = 0;
};
std::vector<ContinuousCurve> continuous_rod_curves(const Context& context) {
    std::vector<ContinuousCurve> out;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_rod(drop_rise.shape)) continue;
        const FlowPoint* rest = context.summary.point(drop_rise.shape, drop_rise.orifice_mm, 0.0);
        if (!rest || !rest->q_kg_s.valid() || 2 * rest->continuous <= rest->finished) continue;
        ContinuousCurve k{&drop_rise, measured(rest->q_kg_s), {0, 0}, {INFINITY, NAN}, {-INFINITY, NAN}};
        for (const FlowPoint& point : context.summary.points)
            if (point.point.shape == drop_rise.shape && same_value(point.point.orifice_mm, drop_rise.orifice_mm) &&
                point.point.rotation_hz > 0 && point.q_kg_s.valid()) {
                const Measured q = measured(point.q_kg_s);
                k.mean_rotating.value += q.value, k.mean_rotating.error += q.error * q.error, ++k.rotating;
                if (q.value < k.lowest.value) k.lowest = q;
                if (q.value > k.highest.value) k.highest = q;
            }
        if (k.rotating == 0) continue;
        k.mean_rotating = {k.mean_rotating.value / k.rotating, std::sqrt(k.mean_rotating.error) / k.rotating};
        out.push_back(k);
    }
    return out;
}

// a / b with first-order errors.
Measured quotient(const Measured& a, const Measured& b) {
    const double r = a.value / b.value;
    return {r, std::abs(r) * std::hypot(a.error / a.value, b.error / b.value)};
}

Judgement rotation_halves_rod_flow(const Context& context) {
    const double value = context.number("value", 0.5);
    Judgement judgement;
    judgement.rule =
        "rod curves whose f = 0 runs flow continuously (most seeds): drop = 1 - (mean rotating Q)/Q(0) with its "
        "error; agrees if above " +
        percent(value) + " by more than 2 σ, disagrees if below by 2 σ; majority";
    Tally tally;
    for (const ContinuousCurve& k : continuous_rod_curves(context)) {
        Measured drop = minus_one(quotient(k.mean_rotating, k.q0));
        drop.value = -drop.value;
        const Side where = side(drop, value);
        tally.add(where == Side::above   ? Outcome::agrees
                  : where == Side::below ? Outcome::disagrees
                                         : Outcome::unresolved,
                  k.curve->shape + ", D = " + number_text(k.curve->orifice_mm) + ": " + pm_percent(drop));
    }
    return tally.majority_of(judgement, "no rod curve flowing continuously at f = 0 with rotating runs");
}

Judgement rate_hardly_depends_on_rotation(const Context& context) {
    const double tol = context.number("tolerance", 0.25);
    Judgement judgement;
    judgement.rule =
        "the same curves with two or more rotating frequencies: spread = largest / smallest rotating Q - 1 with "
        "its error; agrees if below " +
        percent(tol) +
        " by more than 2 σ, disagrees if above by 2 σ, else "
        "unresolved (one point can decide neither); majority";
    Tally tally;
    for (const ContinuousCurve& k : continuous_rod_curves(context)) {
        if (k.rotating < 2) continue;  // a single rotating f: nothing to compare
        const Measured spread = minus_one(quotient(k.highest, k.lowest));
        const Side where = side(spread, tol);
        tally.add(where == Side::below   ? Outcome::agrees
                  : where == Side::above ? Outcome::disagrees
                                         : Outcome::unresolved,
                  k.curve->shape + ", D = " + number_text(k.curve->orifice_mm) + ": " + pm_percent(spread) + " over " +
                      std::to_string(k.rotating) + " rotations");
    }
    return tally.majority_of(judgement, "no continuously flowing rod curve with two rotating frequencies");
}

Judgement exponential_below_3(const Context& context) {
    const double limit = context.number("value", 3.0), tol = context.number("tolerance", 0.1);
    Judgement judgement;
    judgement.rule =
        "rods, each shape and f with three or more orifices at D/d* <= " + number_text(limit + 0.5) +
        ": Q = A exp(kappa D) "
        "fitted there; agrees if more than half of the fits converge with an rms relative residual of at most " +
        percent(tol);
    Vote vote;
    for (const ShapeInfo& shape : context.summary.data.shapes) {
        if (shape.is_sphere) continue;
        std::map<double, DataSeries> by_f;
        for (const FlowPoint& point : context.summary.points)
            if (point.point.shape == shape.label && point.q_kg_s.valid() && point.q_kg_s.mean > 0 &&
                point.point.orifice_mm / shape.d_star_mm <= limit + 0.5) {
                by_f[point.point.rotation_hz].x.push_back(point.point.orifice_mm);
                by_f[point.point.rotation_hz].y.push_back(1e3 * point.q_kg_s.mean);
            }
        for (const auto& [f, series] : by_f) {
            if (series.x.size() < 3) continue;
            const FitResult fit = fit_exponential(series);
            vote.add(fit.ok && fit.rms_relative_residual <= tol,
                     shape.label + ", " + number_text(f) + " Hz: " +
                         (fit.ok ? "kappa " + fixed(fit.parameters[1].value, 3) + " /mm, rms " +
                                       percent(fit.rms_relative_residual)
                                 : "no fit"));
        }
    }
    return vote.judge(judgement, "no rod with three orifices at D/d* <= " + number_text(limit + 0.5));
}

Judgement bottom_alignment(const Context& context) {
    const double value = context.number("value", 15.0), tol = context.number("tolerance", 10.0);
    Judgement judgement;
    judgement.rule =
        "theta: in-plane angle between the axis of a rod touching the rotating bottom (outside the orifice, tilt "
        "below 30 degrees) and the bottom's motion, in [0, 90] degrees (45 for random orientation), from the run "
        "files' snapshots in the stationary window; agrees if the mean over the rotating rod runs is within " +
        number_text(tol) + " degrees of " + number_text(value);
    double sum = 0;
    int n = 0;
    for (const BottomAngle& b : context.fields.bottom_angles) {
        if (b.rods == 0) continue;
        sum += b.mean_deg, ++n;
        list_item(judgement.value, b.point.shape + ", D = " + number_text(b.point.orifice_mm) + ", " +
                                       number_text(b.point.rotation_hz) + " Hz: " + fixed(b.mean_deg, 1) + " ± " +
                                       fixed(b.stderr_deg, 1) + " deg (" + std::to_string(b.rods) + " rods)");
    }
    if (n == 0) return judgement.value = "needs run files of rotating rod runs (artifact 'run_file')", judgement;
    const double mean = sum / n;
    judgement.value = "mean " + fixed(mean, 1) + " deg; " + judgement.value;
    judgement.verdict = std::abs(mean - value) <= tol ? Verdict::agrees : Verdict::disagrees;
    return judgement;
}

}  // namespace

void add_experiment_rules(std::map<std::string, Rule>& rules) {
    rules["exp_rotation_lowers_rod_flow_by_half"] = rotation_halves_rod_flow;
    rules["exp_rate_hardly_depends_on_rotation"] = rate_hardly_depends_on_rotation;
    rules["exp_exponential_below_3_d"] = exponential_below_3;
    rules["exp_bottom_alignment_15_deg"] = bottom_alignment;
}

}  // namespace silo::reports::claim_rules
