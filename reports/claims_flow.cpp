// The claims about Q (Figs. 2 to 5): drop and rise with f, the orifice dependence, the fits.
#include <algorithm>

#include "reports/claim_rules.hpp"

namespace silo::reports::claim_rules {

namespace {

Judgement rods_drop_up_to_70(const Context& c) {
    const double value = c.number("value", 0.70), tol = c.number("tolerance", 0.15);
    Judgement j;
    j.rule = "agrees if the largest drop 1 - Q_min/Q(0) over all rod (shape, D) curves is within ±" + percent(tol) +
             " (absolute) of " + percent(value);
    const auto rods = curves_where(c, [&](const DropRise& d) { return c.is_rod(d.shape) && d.drop.valid(); });
    if (rods.empty()) return j.value = "no rod curve with Q at f = 0 and f > 0", j;
    // The largest drop is the smallest ratio Q_min / Q(0).
    const DropRise* best = *std::min_element(rods.begin(), rods.end(), [](auto* a, auto* b) { return a->drop.mean < b->drop.mean; });
    const double drop = 1 - best->drop.mean;
    j.value = percent(drop) + " (" + best->shape + ", D = " + g4(best->orifice_mm) + " mm, f_min = " + g4(best->f_min) + " Hz)";
    j.verdict = std::abs(drop - value) <= tol ? Verdict::agrees : Verdict::disagrees;
    return j;
}

Judgement rods_drop_largest_for_longest(const Context& c) {
    Judgement j;
    j.rule = "agrees if the rod shape with the largest L/d has the largest mean drop (mean of 1 - Q_min/Q(0) over its "
             "orifices) among the rods; needs two rod shapes";
    const auto rods = curves_where(c, [&](const DropRise& d) { return c.is_rod(d.shape); });
    const auto means = mean_by_shape(rods, false);
    if (means.size() < 2) return j.value = "fewer than two rod shapes with drop data", j;
    std::set<std::string> shapes;
    for (const auto& [shape, m] : means) shapes.insert(shape), list_item(j.value, shape + ": " + percent(1 - m));
    const std::string longest = longest_rod(c, shapes)->label;
    const auto largest = std::min_element(means.begin(), means.end(), [](auto& a, auto& b) { return a.second < b.second; });
    j.verdict = largest->first == longest ? Verdict::agrees : Verdict::disagrees;
    return j;
}

Judgement rods_minimum_at(const Context& c) {
    const auto [lo, hi] = c.range(0.16, 0.32);
    Judgement j;
    j.rule = "agrees if more than half of the rod (shape, D) curves with at least three frequencies have their smallest "
             "mean Q at " + g4(lo) + " <= f <= " + g4(hi) + " Hz";
    int yes = 0, total = 0;
    std::map<double, int> where;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_rod(d.shape)) continue;
        int n = 0;
        for (const FlowPoint& p : c.s.points)
            if (p.point.shape == d.shape && p.point.orifice_mm == d.orifice_mm && p.q_kg_s.valid()) ++n;
        if (n < 3) continue;
        ++total;
        ++where[d.f_min];
        if (d.f_min >= lo - 1e-6 && d.f_min <= hi + 1e-6) ++yes;
    }
    if (total == 0) return j.value = "no rod curve with three or more frequencies", j;
    j.value = count_text(yes, total, "curves; f_min:");
    for (const auto& [f, n] : where) j.value += " " + g4(f) + " Hz (" + std::to_string(n) + ")";
    j.verdict = majority(yes, total);
    return j;
}

Judgement rods_rise_after_minimum(const Context& c) {
    const auto [lo, hi] = c.range(1.0, 2.0);
    Judgement j;
    j.rule = "agrees if more than half of the rod curves have " + g4(lo) + " < Q(f_top)/Q_min <= " + g4(hi) +
             " (f_top: the fastest rotation run)";
    int yes = 0, total = 0;
    double smallest = INFINITY, largest = 0;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_rod(d.shape) || !d.rise.valid()) continue;
        ++total;
        smallest = std::min(smallest, d.rise.mean);
        largest = std::max(largest, d.rise.mean);
        if (d.rise.mean > lo && d.rise.mean <= hi) ++yes;
    }
    if (total == 0) return j.value = "no rod curve", j;
    j.value = count_text(yes, total, "curves; Q(f_top)/Q_min from ") + fixed(smallest, 2) + " to " + fixed(largest, 2);
    j.verdict = majority(yes, total);
    return j;
}

Judgement rods_rise_larger_for_longer(const Context& c) {
    Judgement j;
    j.rule = "agrees if the mean rise Q(f_top)/Q_min (over its orifices) of the longest rod exceeds that of the "
             "shortest rod; needs two rod shapes";
    const auto rods = curves_where(c, [&](const DropRise& d) { return c.is_rod(d.shape); });
    const auto means = mean_by_shape(rods, true);
    if (means.size() < 2) return j.value = "fewer than two rod shapes with rise data", j;
    std::set<std::string> shapes;
    for (const auto& [shape, m] : means) shapes.insert(shape), list_item(j.value, shape + ": " + fixed(m, 2));
    j.verdict = means.at(longest_rod(c, shapes)->label) > means.at(shortest_rod(c, shapes)->label) ? Verdict::agrees
                                                                                                    : Verdict::disagrees;
    return j;
}

Judgement rods_rise_larger_for_smaller_orifices(const Context& c) {
    Judgement j;
    j.rule = "agrees if, for more than half of the rod shapes with two or more orifices, the rise Q(f_top)/Q_min at the "
             "smallest D exceeds that at the largest D";
    Vote vote;
    for (const ShapeInfo& shape : c.s.data.shapes) {
        if (shape.is_sphere) continue;
        const auto list = curves_where(c, [&](const DropRise& d) { return d.shape == shape.label && d.rise.valid(); });
        if (list.size() < 2) continue;
        const bool larger = list.front()->rise.mean > list.back()->rise.mean;  // curves are sorted by D
        vote.add(larger, shape.label + ": " + fixed(list.front()->rise.mean, 2) + " at " + g4(list.front()->orifice_mm) +
                             " mm, " + fixed(list.back()->rise.mean, 2) + " at " + g4(list.back()->orifice_mm) + " mm");
    }
    return vote.judge(j, "no rod shape with rise data at two orifices");
}

Judgement spheres_rise_small_orifices(const Context& c) {
    const double limit = c.number("value", 48);
    const auto [lo, hi] = c.range(1.0, 1.3);
    Judgement j;
    j.rule = "agrees if more than half of the sphere curves with D < " + g4(limit) + " mm have " + g4(lo) +
             " < Q(f_top)/Q(0) <= " + g4(hi);
    Vote vote;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_sphere(d.shape) || d.orifice_mm >= limit) continue;
        const SeedMean r = ratio(d.q_top, d.q0);
        if (!r.valid()) continue;
        vote.add(r.mean > lo && r.mean <= hi, "D = " + g4(d.orifice_mm) + " mm: " + fixed(r.mean, 3));
    }
    return vote.judge(j, "no sphere curve with D < " + g4(limit) + " mm");
}

Judgement spheres_weak_dependence(const Context& c) {
    const double limit = c.number("value", 48), tol = c.number("tolerance", 0.10);
    Judgement j;
    j.rule = "agrees if every sphere curve with D >= " + g4(limit) + " mm has a drop 1 - Q_min/Q(0) and a rise "
             "Q(f_top)/Q_min - 1 both at most " + percent(tol) + " (twice the paper's 5 %)";
    double drop = 0, rise = 0;
    int total = 0;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_sphere(d.shape) || d.orifice_mm < limit || !d.drop.valid() || !d.rise.valid()) continue;
        ++total;
        drop = std::max(drop, 1 - d.drop.mean);
        rise = std::max(rise, d.rise.mean - 1);
    }
    if (total == 0) return j.value = "no sphere curve with D >= " + g4(limit) + " mm", j;
    j.value = "largest drop " + percent(drop) + ", largest rise " + percent(rise) + " (" + std::to_string(total) + " curves)";
    j.verdict = drop <= tol && rise <= tol ? Verdict::agrees : Verdict::disagrees;
    return j;
}

Judgement no_stationary_flow(const Context& c) {
    const double value = c.number("value", 5), tol = c.number("tolerance", 1);
    Judgement j;
    j.rule = "f = 0 only; a (shape, D) has stationary flow when more than half of its finished seeds are classified "
             "continuous. Agrees if no point below D/d* = " + g4(value - tol) + " flows, every point above " + g4(value + tol) +
             " flows, and there are points on both sides of " + g4(value) + "; disagrees on a counterexample";
    bool below = false, above = false, counter = false;
    for (const ShapeInfo& shape : c.s.data.shapes) {
        double lo = -1, hi = -1;  // largest D/d* without, smallest with stationary flow
        for (const FlowPoint& p : c.s.points) {
            if (p.point.shape != shape.label || !same_value(p.point.rotation_hz, 0.0) || p.finished == 0) continue;
            const double x = p.point.orifice_mm / shape.d_star_mm;
            const bool flows = 2 * p.continuous > p.finished;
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
        list_item(j.value, shape.label + ": " + text);
    }
    if (j.value.empty()) return j.value = "no finished run at f = 0", j;
    j.verdict = counter ? Verdict::disagrees : below && above ? Verdict::agrees : Verdict::not_enough_data;
    return j;
}

// kappa of the rods' exponential fits over the smaller orifices, per shape and f.
std::vector<std::pair<double, double>> simulated_kappas(const Context& c) {
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : c.s.fits)
        if (c.is_rod(f.shape) && f.exponential.ok) values.emplace_back(f.exponential.parameters[1].value, f.exponential.parameters[1].error);
    return values;
}

// kappa of the measured points (--experiment), fitted the same way per shape and f.
std::vector<std::pair<double, double>> measured_kappas(const Context& c) {
    std::map<std::pair<std::string, double>, DataSeries> measured;
    for (const ExperimentPoint& e : c.s.experiment)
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

Judgement judge_kappa(const std::vector<std::pair<double, double>>& values, double value, double tol, Judgement j) {
    const auto [mean, error] = mean_and_error(values);
    j.value = pm(mean, error, 4) + " /mm (" + std::to_string(values.size()) + " fits)";
    const double margin = std::max(std::isfinite(error) ? 2 * error : 0.0, tol * value);
    j.verdict = std::abs(mean - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    return j;
}

// The simulation paper's own kappa: what a faithful reproduction must give.
Judgement kappa_sim(const Context& c) {
    const double value = c.number("value", 0.084), tol = c.number("tolerance", 0.2);
    Judgement j;
    j.rule = "kappa: mean over the rods' exponential fits Q = A exp(kappa D) (one per shape and f, over the smaller "
             "orifices), error: standard error of that mean. Agrees if within two errors or " + percent(tol) + " of " +
             g4(value) + " /mm (the paper's simulation value)";
    const auto values = simulated_kappas(c);
    if (values.empty()) return j.value = "no exponential fit (needs 3 orifices of a rod at one f)", j;
    return judge_kappa(values, value, tol, j);
}

// The experiment's kappa is a statement about the experiment: judged on the measured points
// (--experiment), never on the simulation (the paper itself finds 0.084 there, not 0.13).
Judgement kappa_exp(const Context& c) {
    const double value = c.number("value", 0.13), tol = c.number("tolerance", 0.2);
    Judgement j;
    j.rule = "kappa fitted to the measured points of the experiment file (rods, per shape and f, the smaller "
             "orifices, as for the simulation); agrees if within two errors or " + percent(tol) + " of " + g4(value) +
             " /mm. The simulated kappa is shown for comparison only";
    const auto values = measured_kappas(c);
    const auto simulated = simulated_kappas(c);
    std::string sim_text;
    if (!simulated.empty()) {
        const auto [m, e] = mean_and_error(simulated);
        sim_text = "; simulated: " + pm(m, e, 4) + " /mm";
    }
    if (values.empty()) return j.value = "no experiment file with three or more orifices of a rod at one f" + sim_text, j;
    j = judge_kappa(values, value, tol, j);
    j.value = "experiment file: " + j.value + sim_text;
    return j;
}

// Rods: every curve has some f > 0 with a lower Q than at f = 0 (Fig. 2: the drop is seen for
// every L/d and D the paper ran).
Judgement rods_rotation_lowers_q(const Context& c) {
    Judgement j;
    j.rule = "agrees if every rod (shape, D) curve with Q at f = 0 and f > 0 has Q_min/Q(0) < 1 (some rotation lowers "
             "the mean Q); disagrees on a curve whose every rotating Q is at least Q(0)";
    int lower = 0, total = 0;
    std::string counter;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_rod(d.shape) || !d.drop.valid()) continue;
        ++total;
        if (d.drop.mean < 1) ++lower;
        else counter += (counter.empty() ? "" : ", ") + d.shape + " D = " + g4(d.orifice_mm) + " mm";
    }
    if (total == 0) return j.value = "no rod curve with Q at f = 0 and f > 0", j;
    j.value = count_text(lower, total, "rod curves drop") + (counter.empty() ? "" : "; not: " + counter);
    j.verdict = lower == total ? Verdict::agrees : Verdict::disagrees;
    return j;
}

Judgement small_orifice_exponent(const Context& c) {
    const double value = c.number("value", 2.5);
    Judgement j;
    j.rule = "n: mean of the rods' power-law exponents over the smaller orifices (per shape and f), error: standard "
             "error of the mean. Agrees if n - 2 errors > " + g4(value) + ", disagrees if n <= " + g4(value) +
             ", else not enough data";
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : c.s.fits)
        if (c.is_rod(f.shape) && f.power_small.ok) values.emplace_back(f.power_small.parameters[1].value, f.power_small.parameters[1].error);
    if (values.empty()) return j.value = "no power-law fit of rods", j;
    const auto [mean, error] = mean_and_error(values);
    j.value = "n = " + pm(mean, error, 2) + " (" + std::to_string(values.size()) + " fits)";
    if (mean <= value) j.verdict = Verdict::disagrees;
    else if (std::isfinite(error) && mean - 2 * error > value) j.verdict = Verdict::agrees;
    return j;
}

Judgement large_orifice_exponent(const Context& c) {
    const double value = c.number("value", 2.5), tol = c.number("tolerance", 0.25);
    Judgement j;
    j.rule = "n: mean of every shape's power-law exponent over the larger orifices (per shape and f), error: "
             "standard error of the mean. Agrees if within two errors or ±" + g4(tol) + " of " + g4(value);
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : c.s.fits)
        if (f.power_large.ok) values.emplace_back(f.power_large.parameters[1].value, f.power_large.parameters[1].error);
    if (values.empty()) return j.value = "no power-law fit", j;
    const auto [mean, error] = mean_and_error(values);
    j.value = "n = " + pm(mean, error, 2) + " (" + std::to_string(values.size()) + " fits)";
    const double margin = std::max(std::isfinite(error) ? 2 * error : 0.0, tol);
    j.verdict = std::abs(mean - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    return j;
}

Judgement spheres_beverloo(const Context& c) {
    const auto [k_lo, k_hi] = c.range(0.0, 4.0);
    const double tol = c.number("tolerance", 0.05);
    Judgement j;
    j.rule = "agrees if more than half of the spheres' Beverloo fits (one per f) converge with " + g4(k_lo) + " <= k <= " +
             g4(k_hi) + " and an rms relative residual of at most " + percent(tol);
    Vote vote;
    for (const ShapeFits& f : c.s.fits) {
        if (!c.is_sphere(f.shape) || f.points < 3) continue;
        vote.count(f.beverloo.ok && f.beverloo.parameters[1].value >= k_lo && f.beverloo.parameters[1].value <= k_hi &&
                   f.beverloo.rms_relative_residual <= tol);
        if (f.beverloo.ok)
            vote.list("f = " + g4(f.rotation_hz) + ": k = " + pm(f.beverloo.parameters[1].value, f.beverloo.parameters[1].error, 2) +
                      ", rms " + fixed(100 * f.beverloo.rms_relative_residual, 1) + " %");
    }
    j = vote.judge(j, "no sphere data at three or more orifices");
    if (vote.total > 0) j.value = count_text(vote.yes, vote.total, "fits; ") + j.value;
    return j;
}

}  // namespace

void add_flow_rules(std::map<std::string, Rule>& t) {
    t["rods_drop_up_to_70"] = rods_drop_up_to_70;
    t["rods_drop_largest_for_longest"] = rods_drop_largest_for_longest;
    t["rods_minimum_at_016_032"] = rods_minimum_at;
    t["rods_rise_after_minimum"] = rods_rise_after_minimum;
    t["rods_rise_larger_for_longer"] = rods_rise_larger_for_longer;
    t["rods_rise_larger_for_smaller_orifices"] = rods_rise_larger_for_smaller_orifices;
    t["rods_rotation_lowers_q_every_case"] = rods_rotation_lowers_q;
    t["spheres_rise_small_orifices"] = spheres_rise_small_orifices;
    t["spheres_weak_dependence_large_orifices"] = spheres_weak_dependence;
    t["no_stationary_flow_below_5_dstar"] = no_stationary_flow;
    t["kappa_sim"] = kappa_sim;
    t["kappa_exp"] = kappa_exp;
    t["rods_small_orifice_exponent_above_5_2"] = small_orifice_exponent;
    t["large_orifice_exponent_5_2"] = large_orifice_exponent;
    t["spheres_beverloo"] = spheres_beverloo;
}

}  // namespace silo::reports::claim_rules
