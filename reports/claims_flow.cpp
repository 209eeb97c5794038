// The claims about Q (Figs. 2 to 5): drop and rise with f, the orifice dependence, the fits.
#include <algorithm>

#include "reports/claim_rules.hpp"

namespace silo::reports::claim_rules {

namespace {

// The mean of measured values; its error from theirs (NaN if one has none).
Measured mean_of(const std::vector<Measured>& values) {
    Measured measured{0, 0};
    for (const Measured& v : values) measured.value += v.value, measured.error += v.error * v.error;
    measured.value /= values.size();
    measured.error = std::sqrt(measured.error) / values.size();
    return measured;
}

// The Q(f) points of one curve with a flow rate, by f.
std::vector<const FlowPoint*> curve_points(const Context& context, const std::string& shape, double D) {
    std::vector<const FlowPoint*> out;
    for (const FlowPoint& point : context.summary.points)
        if (point.point.shape == shape && same_value(point.point.orifice_mm, D) && point.q_kg_s.valid())
            out.push_back(&point);
    return out;
}

std::string curve_name(const DropRise& drop_rise) {
    return drop_rise.shape + ", D = " + number_text(drop_rise.orifice_mm) + " mm";
}

// A maximum over all of the paper's cases: the paper's value is the largest drop of its rod
// curves (Fig. 3a), so a campaign with fewer curves can bear it out ("consistent") or refute it
// (a larger drop beyond the errors), and agree only with as many curves as the paper ran.
Judgement rods_drop_up_to_70(const Context& context) {
    const double value = context.number("value", 0.70), tol = context.number("tolerance", 0.05);
    const int needed = paper_cases(context, 12);
    Judgement judgement;
    judgement.rule =
        "drop = 1 - Q_min/Q(0) of each rod (shape, D) curve, with its error. The paper's value is a "
        "maximum over its " +
        std::to_string(needed) + " rod curves (3 L/d x 4 D, Fig. 3a): with fewer curves, a largest drop within 2 σ + " +
        percent(tol) + " (reading of Fig. 3a) of " + percent(value) +
        " or below it is consistent (n of N cases), one above it by more disagrees; with all of them, "
        "agrees if the largest is within 2 σ + " +
        percent(tol) + " of " + percent(value);
    std::vector<std::pair<const DropRise*, Measured>> drops;
    for (const DropRise& drop_rise : context.summary.curves)
        if (context.is_rod(drop_rise.shape) && drop_rise.drop.valid())
            drops.push_back({&drop_rise, minus_one(measured(drop_rise.drop))});
    if (drops.empty()) return judgement.value = "no rod curve with Q at f = 0 and f > 0", judgement;
    for (auto& [drop_rise, m] : drops) m.value = -m.value;  // 1 - ratio
    const auto best = *std::max_element(drops.begin(), drops.end(), [](auto& a, auto& b) { return a.second.value < b.second.value; });
    const Measured& drop = best.second;
    const double margin = (drop.has_error() ? kSigmas * drop.error : 0.0) + tol;
    judgement.value = "largest drop " + pm_percent(drop) + " (" + curve_name(*best.first) +
                      ", f_min = " + number_text(best.first->f_min) + " Hz), " + std::to_string(drops.size()) + " of " +
                      std::to_string(needed) + " curves";
    if (!drop.has_error()) return judgement.value += "; no error", judgement;
    if (drop.value - value > margin)
        judgement.verdict = Verdict::disagrees;
    else if (static_cast<int>(drops.size()) >= needed)
        judgement.verdict = std::abs(drop.value - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    else
        judgement.verdict = Verdict::consistent, judgement.value += "; consistent (" + std::to_string(drops.size()) +
                                                                    " of " + std::to_string(needed) + " cases)";
    return judgement;
}

// A rod shape's ratio (drop or rise) at each orifice where its curve measured one.
std::map<std::string, std::map<double, Measured>> measured_by_shape(const Context& context, bool rise) {
    std::map<std::string, std::map<double, Measured>> out;
    for (const DropRise& drop_rise : context.summary.curves)
        if (context.is_rod(drop_rise.shape) && (rise ? drop_rise.rise : drop_rise.drop).valid())
            out[drop_rise.shape][drop_rise.orifice_mm] = measured(rise ? drop_rise.rise : drop_rise.drop);
    return out;
}

std::string orifice_list(const std::vector<double>& orifices) {
    std::string text;
    for (double D : orifices) text += (text.empty() ? "" : ", ") + number_text(D);
    return text + " mm";
}

// The longest against the shortest rod: a trend over L/d needs two rod shapes, compared at the
// orifices both ran (the drop and the rise also change with D, so means over different
// orifices would compare D as much as L/d), and a difference beyond the errors.
Judgement longest_against_shortest(const Context& context, bool rise, Judgement judgement) {
    const auto by_shape = measured_by_shape(context, rise);
    if (by_shape.size() < 2)
        return judgement.value = "needs two rod shapes with " + std::string(rise ? "rise" : "drop") + " data; has " +
                                 std::to_string(by_shape.size()),
               judgement;
    std::set<std::string> shapes;
    for (const auto& [shape, at] : by_shape) shapes.insert(shape);
    const std::string longest_label = longest_rod(context, shapes)->label,
                      shortest_label = shortest_rod(context, shapes)->label;
    const auto& longest_at = by_shape.at(longest_label);
    const auto& shortest_at = by_shape.at(shortest_label);
    std::vector<double> common;
    std::vector<Measured> longest_list, shortest_list;
    for (const auto& [D, m] : longest_at) {
        const auto other = shortest_at.find(D);
        if (other == shortest_at.end()) continue;
        common.push_back(D), longest_list.push_back(m), shortest_list.push_back(other->second);
    }
    if (common.empty()) {
        const auto orifices = [](const std::map<double, Measured>& at) {
            std::vector<double> list;
            for (const auto& [D, m] : at) list.push_back(D);
            return orifice_list(list);
        };
        return judgement.value = "no orifice common to " + longest_label + " (" + orifices(longest_at) + ") and " +
                                 shortest_label + " (" + orifices(shortest_at) + ")",
               judgement;
    }
    const Measured longest = mean_of(longest_list), shortest = mean_of(shortest_list);
    // Shown as the rule states them: the drop as 1 - Q_min/Q(0), the rise as Q(f_top)/Q_min.
    const auto shown = [rise](const Measured& m) { return rise ? m : Measured{1.0 - m.value, m.error}; };
    list_item(judgement.value, "at D = " + orifice_list(common) + ": " + longest_label + " " +
                                   pm_text(shown(longest), 3) + ", " + shortest_label + " " + pm_text(shown(shortest), 3));
    // Drop: a smaller Q_min/Q(0) is a larger drop; rise: a larger Q(f_top)/Q_min.
    const Measured d = rise ? difference(longest, shortest) : difference(shortest, longest);
    judgement.value += "; longest minus shortest " + pm_text(d, 3) + " (" + sigma_text(d) + ")";
    const Side where = side(d, 0.0);
    judgement.verdict = where == Side::above   ? Verdict::agrees
                        : where == Side::below ? Verdict::disagrees
                                               : Verdict::not_enough_data;
    return judgement;
}

Judgement rods_drop_largest_for_longest(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "mean drop (1 - Q_min/Q(0), with its error) of the longest against the shortest rod over the orifices both "
        "ran; needs two rod shapes and a common orifice; agrees if the longest drops more by over 2 σ, disagrees if less by over 2 σ";
    return longest_against_shortest(context, false, judgement);
}

Judgement rods_minimum_at(const Context& context) {
    const auto [lo, hi] = context.range(0.16, 0.32);
    Judgement judgement;
    judgement.rule =
        "rod (shape, D) curves with at least three frequencies: the minimum lies in " + number_text(lo) + "-" +
        number_text(hi) +
        " Hz if the lowest Q there is below every Q outside by more than 2 σ, outside if some Q outside is below "
        "every Q inside by more than 2 σ (or the curve has no f inside); majority of the curves";
    Tally tally;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_rod(drop_rise.shape)) continue;
        const auto points = curve_points(context, drop_rise.shape, drop_rise.orifice_mm);
        if (points.size() < 3) continue;
        const auto inside = [&](const FlowPoint* point) {
            return point->point.rotation_hz >= lo - 1e-6 && point->point.rotation_hz <= hi + 1e-6;
        };
        const FlowPoint *low_in = nullptr, *low_out = nullptr;
        for (const FlowPoint* point : points) {
            const FlowPoint*& slot = inside(point) ? low_in : low_out;
            if (!slot || point->q_kg_s.mean < slot->q_kg_s.mean) slot = point;
        }
        const std::string name = curve_name(drop_rise) + ": f_min " + number_text(drop_rise.f_min) + " Hz";
        if (!low_in) { tally.add(Outcome::disagrees, name + " (no f in the range)"); continue; }
        if (!low_out) { tally.add(Outcome::agrees, name); continue; }
        const Measured gap = difference(measured(low_out->q_kg_s), measured(low_in->q_kg_s));  // > 0: inside lower
        const Side where = side(gap, 0.0);
        tally.add(where == Side::above   ? Outcome::agrees
                  : where == Side::below ? Outcome::disagrees
                                         : Outcome::unresolved,
                  name + " (next lowest outside: " + number_text(low_out->point.rotation_hz) + " Hz, " +
                      sigma_text(gap) + ")");
    }
    return tally.majority_of(judgement, "no rod curve with three or more frequencies");
}

// "Modest": the paper's own numbers bound it. The rods' rise is "much larger" than the spheres'
// (about 5 %), so it must be resolved above 1; and it recovers only part of the drop (Q at
// 1.28 Hz stays below Q(0) in Fig. 2), so Q(f_top)/Q(0) must stay below 1.
Judgement rods_rise_after_minimum(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "modest rise, bounded by the paper's numbers: Q(f_top)/Q_min - 1 above 0 by more than 2 σ (a rise at all) "
        "and Q(f_top)/Q(0) below 1 by more than 2 σ (a partial recovery, as in Fig. 2); disagrees on no rise "
        "(Q(f_top) = Q_min, or the rise below 0 by 2 σ) or on a full recovery (Q(f_top)/Q(0) above 1 by 2 σ); "
        "majority of the rod curves with a minimum below f_top";
    Tally tally;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_rod(drop_rise.shape) || !drop_rise.rise.valid()) continue;
        const Measured rise = minus_one(measured(drop_rise.rise)),
                       recovery = minus_one(measured(ratio(drop_rise.q_top, drop_rise.q0)));
        const std::string name =
            curve_name(drop_rise) + ": rise " + pm_percent(rise) + ", Q(f_top)/Q(0) - 1 " + pm_percent(recovery);
        if (same_value(drop_rise.f_min, drop_rise.f_top)) {
            tally.add(Outcome::disagrees, name + " (minimum at f_top)");
            continue;
        }
        const Side r = side(rise, 0.0), full = side(recovery, 0.0);
        if (r == Side::below || full == Side::above) tally.add(Outcome::disagrees, name);
        else if (r == Side::above && full == Side::below) tally.add(Outcome::agrees, name);
        else tally.add(Outcome::unresolved, name);
    }
    return tally.majority_of(judgement, "no rod curve with a rise");
}

Judgement rods_rise_larger_for_longer(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "mean rise (Q(f_top)/Q_min, with its error) of the longest against the shortest rod over the orifices "
        "both ran; needs two rod shapes and a common orifice; agrees if the longest rises more by over 2 σ, disagrees if less by over 2 σ";
    return longest_against_shortest(context, true, judgement);
}

Judgement rods_rise_larger_for_smaller_orifices(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "rod shapes with rise data at two or more orifices: the rise Q(f_top)/Q_min at the smallest D against "
        "that at the largest, beyond 2 σ of their combined error; majority of the shapes";
    Tally tally;
    for (const ShapeInfo& shape : context.summary.data.shapes) {
        if (shape.is_sphere) continue;
        const auto list = curves_where(context, [&](const DropRise& drop_rise) {
            return drop_rise.shape == shape.label && drop_rise.rise.valid();
        });
        if (list.size() < 2) continue;
        // Smallest D minus largest (curves are sorted by D): above 0 where the smaller orifice rises more.
        const Measured gap = difference(measured(list.front()->rise), measured(list.back()->rise));
        const Side where = side(gap, 0.0);
        tally.add(where == Side::above   ? Outcome::agrees
                  : where == Side::below ? Outcome::disagrees
                                         : Outcome::unresolved,
                  shape.label + ": " + pm_text(measured(list.front()->rise), 2) + " at " +
                      number_text(list.front()->orifice_mm) + " mm, " + pm_text(measured(list.back()->rise), 2) +
                      " at " + number_text(list.back()->orifice_mm) + " mm");
    }
    return tally.majority_of(judgement, "no rod shape with rise data at two orifices");
}

// A weak change of the paper's size (about `expected`, bounded by `bound`): resolved above 0 and
// at most the bound (within the errors) agrees; above the bound by 2 σ disagrees, and so does
// a flat one whose errors would have shown a change of the paper's size; otherwise unresolved.
Outcome weak_change(const Measured& measured, double expected, double bound) {
    const Side zero = side(measured, 0.0);
    if (zero == Side::no_error) return Outcome::unresolved;
    if (side(measured, bound) == Side::above) return Outcome::disagrees;
    if (zero == Side::above) return Outcome::agrees;
    return side(measured, expected) == Side::below ? Outcome::disagrees : Outcome::unresolved;
}

Judgement spheres_rise_small_orifices(const Context& context) {
    const double limit = context.number("value", 48);
    const auto [lo, hi] = context.range(1.0, 1.10);
    Judgement judgement;
    judgement.rule = "sphere curves with D < " + number_text(limit) +
                     " mm: r = Q(f_top)/Q(0) - 1 with its error. \"Slight\" from the "
                     "paper's own number for spheres (about 5 %): r above " +
                     percent(lo - 1) + " by more than 2 σ and at most " + percent(hi - 1) +
                     " (twice 5 %) within 2 σ agrees; above that, or flat where 2 σ would have shown 5 %, "
                     "disagrees; majority of the curves";
    Tally tally;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_sphere(drop_rise.shape) || drop_rise.orifice_mm >= limit) continue;
        const SeedMean top_ratio = ratio(drop_rise.q_top, drop_rise.q0);
        if (!top_ratio.valid()) continue;
        const Measured m = minus_one(measured(top_ratio));
        tally.add(weak_change({m.value - (lo - 1), m.error}, 0.05, hi - lo),
                  "D = " + number_text(drop_rise.orifice_mm) + " mm: " + pm_percent(m));
    }
    return tally.majority_of(judgement, "no sphere curve with D < " + number_text(limit) + " mm");
}

Judgement spheres_weak_dependence(const Context& context) {
    const double limit = context.number("value", 48), expected = 0.05, tol = context.number("tolerance", 0.10);
    Judgement judgement;
    judgement.rule = "sphere curves with D >= " + number_text(limit) +
                     " mm: dip 1 - Q_min/Q(0) and rise Q(f_top)/Q_min - 1, each with its error. Weak, from the "
                     "paper's own numbers (about 5 % each): both above 0 by more than 2 σ and at most " +
                     percent(tol) + " (twice 5 %) within 2 σ agrees; one above " + percent(tol) +
                     " by 2 σ, or flat (below 5 % by 2 σ), disagrees; otherwise unresolved. Every curve must agree";
    Tally tally;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_sphere(drop_rise.shape) || drop_rise.orifice_mm < limit || !drop_rise.drop.valid()) continue;
        if (!(drop_rise.f_top > drop_rise.f_min)) {
            // The minimum is at the fastest rotation run: the rise after it is not measured.
            tally.add(Outcome::unresolved, "D = " + number_text(drop_rise.orifice_mm) +
                                               " mm: no rotation faster than f_min = " + number_text(drop_rise.f_min) +
                                               " Hz, so no rise");
            continue;
        }
        Measured dip = minus_one(measured(drop_rise.drop));
        dip.value = -dip.value;
        const Measured rise = minus_one(measured(drop_rise.rise));
        const Outcome a = weak_change(dip, expected, tol), b = weak_change(rise, expected, tol);
        const Outcome both = a == Outcome::disagrees || b == Outcome::disagrees ? Outcome::disagrees
                             : a == Outcome::agrees && b == Outcome::agrees     ? Outcome::agrees
                                                                                : Outcome::unresolved;
        tally.add(both, "D = " + number_text(drop_rise.orifice_mm) + " mm: dip " + pm_percent(dip) + " (" +
                            sigma_text(dip) + "), rise " + pm_percent(rise) + " (" + sigma_text(rise) + ")");
    }
    Judgement out = tally.majority_of(judgement, "no sphere curve with D >= " + number_text(limit) + " mm");
    if (tally.disagree > 0) out.verdict = Verdict::disagrees;
    else if (tally.unresolved > 0) out.verdict = Verdict::not_enough_data;
    return out;
}

Judgement no_stationary_flow(const Context& context) {
    const double value = context.number("value", 5), tol = context.number("tolerance", 1);
    Judgement judgement;
    judgement.rule =
        "f = 0 only; a (shape, D) has stationary flow when more than half of its finished seeds are classified "
        "continuous. Agrees if no point below D/d* = " +
        number_text(value - tol) + " flows, every point above " + number_text(value + tol) +
        " flows, and there are points on both sides of " + number_text(value) + "; disagrees on a counterexample";
    bool below = false, above = false, counter = false;
    for (const ShapeInfo& shape : context.summary.data.shapes) {
        double lo = -1, hi = -1;  // largest D/d* without, smallest with stationary flow
        for (const FlowPoint& point : context.summary.points) {
            if (point.point.shape != shape.label || !same_value(point.point.rotation_hz, 0.0) || point.finished == 0)
                continue;
            const double x = point.point.orifice_mm / shape.d_star_mm;
            const bool flows = 2 * point.continuous > point.finished;
            if (flows && (hi < 0 || x < hi)) hi = x;
            if (!flows && x > lo) lo = x;
            below = below || x <= value;
            above = above || x > value;
            counter = counter || (flows && x < value - tol) || (!flows && x > value + tol);
        }
        if (lo < 0 && hi < 0) continue;
        std::string text = lo < 0 ? "flows at every D (from D/d* = " + fixed(hi, 1) + ")"
                           : hi < 0 ? "no flow at any D (up to D/d* = " + fixed(lo, 1) + ")"
                                    : "no flow up to D/d* = " + fixed(lo, 1) + ", flows from " + fixed(hi, 1);
        list_item(judgement.value, shape.label + ": " + text);
    }
    if (judgement.value.empty()) return judgement.value = "no finished run at f = 0", judgement;
    judgement.verdict = counter ? Verdict::disagrees : below && above ? Verdict::agrees : Verdict::not_enough_data;
    return judgement;
}

// kappa of the rods' exponential fits over the smaller orifices, per shape and f.
std::vector<std::pair<double, double>> simulated_kappas(const Context& context) {
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : context.summary.fits)
        if (context.is_rod(f.shape) && f.exponential.ok)
            values.emplace_back(f.exponential.parameters[1].value, f.exponential.parameters[1].error);
    return values;
}

// kappa of the measured points (--experiment), fitted the same way per shape and f.
std::vector<std::pair<double, double>> measured_kappas(const Context& context) {
    std::map<std::pair<std::string, double>, DataSeries> measured;
    for (const ExperimentPoint& e : context.summary.experiment)
        if (e.q_g_s > 0) {
            DataSeries& series = measured[{e.point.shape, e.point.rotation_hz}];
            series.x.push_back(e.point.orifice_mm);
            series.y.push_back(e.q_g_s);
        }
    std::vector<std::pair<double, double>> values;
    for (auto& [key, series] : measured) {
        std::vector<std::size_t> order(series.x.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::sort(order.begin(), order.end(), [&](auto a, auto b) { return series.x[a] < series.x[b]; });
        DataSeries sorted;
        for (std::size_t i : order) sorted.x.push_back(series.x[i]), sorted.y.push_back(series.y[i]);
        const auto [small, unused] = small_large_split(sorted.x.size());
        if (small < 3) continue;
        sorted.x.resize(small);
        sorted.y.resize(small);
        const FitResult fit = fit_exponential(sorted);
        if (fit.ok) values.emplace_back(fit.parameters[1].value, fit.parameters[1].error);
    }
    return values;
}

Judgement judge_kappa(const std::vector<std::pair<double, double>>& values, double value, double tol,
                      Judgement judgement) {
    const auto [mean, error] = mean_and_error(values);
    judgement.value = pm(mean, error, 4) + " /mm (" + std::to_string(values.size()) + " fits)";
    const double margin = std::max(std::isfinite(error) ? 2 * error : 0.0, tol * value);
    judgement.verdict = std::abs(mean - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    return judgement;
}

// The simulation paper's own kappa: what a faithful reproduction must give.
Judgement kappa_sim(const Context& context) {
    const double value = context.number("value", 0.084), tol = context.number("tolerance", 0.2);
    Judgement judgement;
    judgement.rule =
        "kappa: mean over the rods' exponential fits Q = A exp(kappa D) (one per shape and f, over the smaller "
        "orifices), error: standard error of that mean. Agrees if within two errors or " +
        percent(tol) + " of " + number_text(value) + " /mm (the paper's simulation value)";
    const auto values = simulated_kappas(context);
    if (values.empty()) return judgement.value = "no exponential fit (needs 3 orifices of a rod at one f)", judgement;
    return judge_kappa(values, value, tol, judgement);
}

// The experiment's kappa is a statement about the experiment: judged on the measured points
// (--experiment), never on the simulation (the paper itself finds 0.084 there, not 0.13).
Judgement kappa_exp(const Context& context) {
    const double value = context.number("value", 0.13), tol = context.number("tolerance", 0.2);
    Judgement judgement;
    judgement.rule =
        "kappa fitted to the measured points of the experiment file (rods, per shape and f, the smaller "
        "orifices, as for the simulation); agrees if within two errors or " +
        percent(tol) + " of " + number_text(value) + " /mm. The simulated kappa is shown for comparison only";
    const auto values = measured_kappas(context);
    const auto simulated = simulated_kappas(context);
    std::string sim_text;
    if (!simulated.empty()) {
        const auto [m, e] = mean_and_error(simulated);
        sim_text = "; simulated: " + pm(m, e, 4) + " /mm";
    }
    if (values.empty())
        return judgement.value = "no experiment file with three or more orifices of a rod at one f" + sim_text,
               judgement;
    judgement = judge_kappa(values, value, tol, judgement);
    judgement.value = "experiment file: " + judgement.value + sim_text;
    return judgement;
}

// Rods: every curve has some f > 0 with a lower Q than at f = 0 (Fig. 2: the drop is seen for
// every L/d and D the paper ran, its "cases").
Judgement rods_rotation_lowers_q(const Context& context) {
    const int needed = paper_cases(context, 12);
    Judgement judgement;
    judgement.rule =
        "each rod (shape, D) curve: lowered if 1 - Q_min/Q(0) exceeds 2 σ, a counterexample if every rotating Q "
        "is at least Q(0) (Q_min = Q(0)); disagrees on a counterexample, agrees when all of the paper's " +
        std::to_string(needed) + " curves (3 L/d x 4 D) are lowered, consistent (n of N cases) before";
    Tally tally;
    for (const DropRise& drop_rise : context.summary.curves) {
        if (!context.is_rod(drop_rise.shape) || !drop_rise.drop.valid()) continue;
        Measured drop = minus_one(measured(drop_rise.drop));
        drop.value = -drop.value;
        const Outcome outcome = !(drop.value > 0)                ? Outcome::disagrees
                                : side(drop, 0.0) == Side::above ? Outcome::agrees
                                                                 : Outcome::unresolved;
        tally.add(outcome, curve_name(drop_rise) + ": drop " + pm_percent(drop) + " (" + sigma_text(drop) + ")");
    }
    return tally.every(judgement, "no rod curve with Q at f = 0 and f > 0", needed);
}

Judgement small_orifice_exponent(const Context& context) {
    const double value = context.number("value", 2.5);
    Judgement judgement;
    judgement.rule =
        "n: mean of the rods' power-law exponents over the smaller orifices (per shape and f), error: standard "
        "error of the mean. Agrees if n - 2 errors > " +
        number_text(value) + ", disagrees if n <= " + number_text(value) + ", else not enough data";
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : context.summary.fits)
        if (context.is_rod(f.shape) && f.power_small.ok)
            values.emplace_back(f.power_small.parameters[1].value, f.power_small.parameters[1].error);
    if (values.empty()) return judgement.value = "no power-law fit of rods", judgement;
    const auto [mean, error] = mean_and_error(values);
    judgement.value = "n = " + pm(mean, error, 2) + " (" + std::to_string(values.size()) + " fits)";
    if (mean <= value)
        judgement.verdict = Verdict::disagrees;
    else if (std::isfinite(error) && mean - 2 * error > value)
        judgement.verdict = Verdict::agrees;
    return judgement;
}

Judgement large_orifice_exponent(const Context& context) {
    const double value = context.number("value", 2.5), tol = context.number("tolerance", 0.25);
    Judgement judgement;
    judgement.rule =
        "n: mean of every shape's power-law exponent over the larger orifices (per shape and f), error: "
        "standard error of the mean. Agrees if within two errors or ±" +
        number_text(tol) + " of " + number_text(value);
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : context.summary.fits)
        if (f.power_large.ok) values.emplace_back(f.power_large.parameters[1].value, f.power_large.parameters[1].error);
    if (values.empty()) return judgement.value = "no power-law fit", judgement;
    const auto [mean, error] = mean_and_error(values);
    judgement.value = "n = " + pm(mean, error, 2) + " (" + std::to_string(values.size()) + " fits)";
    const double margin = std::max(std::isfinite(error) ? 2 * error : 0.0, tol);
    judgement.verdict = std::abs(mean - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    return judgement;
}

Judgement spheres_beverloo(const Context& context) {
    const auto [k_lo, k_hi] = context.range(0.0, 4.0);
    const double tol = context.number("tolerance", 0.05);
    Judgement judgement;
    judgement.rule = "agrees if more than half of the spheres' Beverloo fits (one per f) converge with " +
                     number_text(k_lo) + " <= k <= " + number_text(k_hi) + " and an rms relative residual of at most " +
                     percent(tol);
    Vote vote;
    for (const ShapeFits& f : context.summary.fits) {
        if (!context.is_sphere(f.shape) || f.points < 3) continue;
        vote.count(f.beverloo.ok && f.beverloo.parameters[1].value >= k_lo && f.beverloo.parameters[1].value <= k_hi &&
                   f.beverloo.rms_relative_residual <= tol);
        if (f.beverloo.ok)
            vote.list("f = " + number_text(f.rotation_hz) +
                      ": k = " + pm(f.beverloo.parameters[1].value, f.beverloo.parameters[1].error, 2) + ", rms " +
                      fixed(100 * f.beverloo.rms_relative_residual, 1) + " %");
    }
    judgement = vote.judge(judgement, "no sphere data at three or more orifices");
    if (vote.total > 0) judgement.value = count_text(vote.yes, vote.total, "fits; ") + judgement.value;
    return judgement;
}

}  // namespace

void add_flow_rules(std::map<std::string, Rule>& rules) {
    rules["rods_drop_up_to_70"] = rods_drop_up_to_70;
    rules["rods_drop_largest_for_longest"] = rods_drop_largest_for_longest;
    rules["rods_minimum_at_016_032"] = rods_minimum_at;
    rules["rods_rise_after_minimum"] = rods_rise_after_minimum;
    rules["rods_rise_larger_for_longer"] = rods_rise_larger_for_longer;
    rules["rods_rise_larger_for_smaller_orifices"] = rods_rise_larger_for_smaller_orifices;
    rules["rods_rotation_lowers_q_every_case"] = rods_rotation_lowers_q;
    rules["spheres_rise_small_orifices"] = spheres_rise_small_orifices;
    rules["spheres_weak_dependence_large_orifices"] = spheres_weak_dependence;
    rules["no_stationary_flow_below_5_dstar"] = no_stationary_flow;
    rules["kappa_sim"] = kappa_sim;
    rules["kappa_exp"] = kappa_exp;
    rules["rods_small_orifice_exponent_above_5_2"] = small_orifice_exponent;
    rules["large_orifice_exponent_5_2"] = large_orifice_exponent;
    rules["spheres_beverloo"] = spheres_beverloo;
}

}  // namespace silo::reports::claim_rules
