// The claims about the fields (Figs. 6 to 10): orifice averages, a_eff, maps.
#include <algorithm>
#include <tuple>

#include "reports/claim_rules.hpp"

namespace silo::reports::claim_rules {

namespace {

// Rod (shape, D) groups compared between two frequencies of their orifice data, beyond 2 σ of
// the combined error (the standard error over seeds; one seed has none: unresolved).
Judgement orifice_shift(
    const Context& context, const std::string& quantity, bool magnitude, bool expect_lower,
    const std::string& from_text, const std::string& to_text,
    const std::function<std::pair<double, double>(const std::string&, double, const std::vector<double>&)>& pick) {
    Judgement judgement;
    judgement.rule =
        "for each rod (shape, D) with orifice averages, " + std::string(magnitude ? "|<" : "<") + quantity +
        (magnitude ? ">|" : ">") + " at " + to_text + " against its value at " + from_text +
        "; a change counts "
        "beyond 2 σ of the combined standard errors over seeds (needs two seeds: one run's orifice averages carry "
        "no error); agrees if more than half are " +
        (expect_lower ? "lower" : "higher") + " beyond 2 σ";
    Tally tally;
    for (const auto& [shape, D] : rod_orifice_groups(context)) {
        const auto fs = orifice_frequencies(context, shape, D, quantity);
        const auto [f_from, f_to] = pick(shape, D, fs);
        if (f_from < 0 || f_to < 0 || same_value(f_from, f_to)) continue;
        const SeedMean* a = orifice_value(context, shape, D, f_from, quantity);
        const SeedMean* b = orifice_value(context, shape, D, f_to, quantity);
        if (!a || !b) continue;
        Measured ma = measured(*a), mb = measured(*b);
        if (magnitude) ma.value = std::abs(ma.value), mb.value = std::abs(mb.value);
        const Measured change = difference(mb, ma);
        const Side where = side(change, 0.0);
        const bool lower = where == Side::below, higher = where == Side::above;
        tally.add(lower || higher ? ((expect_lower ? lower : higher) ? Outcome::agrees : Outcome::disagrees)
                                  : Outcome::unresolved,
                  shape + ", D = " + number_text(D) + ": " + pm_text(ma, 3) + " (" + number_text(f_from) + " Hz) → " +
                      pm_text(mb, 3) + " (" + number_text(f_to) + " Hz), " + sigma_text(change));
    }
    return tally.majority_of(judgement, "no rod orifice averages at the two frequencies");
}

// f = 0 and the slowest rotation with data.
std::pair<double, double> rest_and_slowest(const std::vector<double>& frequencies) {
    if (frequencies.size() < 2 || !same_value(frequencies.front(), 0.0)) return {-1, -1};
    return {frequencies[0], frequencies[1]};
}

Judgement orifice_vz_drops(const Context& context) {
    return orifice_shift(
        context, "v_z", true, true, "f = 0", "the f of Q's minimum (the slowest rotation if Q is lowest at f = 0)",
        [&](const std::string& shape, double D, const std::vector<double>& frequencies) -> std::pair<double, double> {
            if (frequencies.size() < 2 || !same_value(frequencies.front(), 0.0)) return {-1, -1};
            for (const DropRise& drop_rise : context.summary.curves)
                if (drop_rise.shape == shape && same_value(drop_rise.orifice_mm, D) && drop_rise.f_min > 0 &&
                    std::count_if(frequencies.begin(), frequencies.end(),
                                  [&](double f) { return same_value(f, drop_rise.f_min); }))
                    return {0.0, drop_rise.f_min};
            return {0.0, frequencies[1]};
        });
}

Judgement orifice_phi_rises(const Context& context) {
    return orifice_shift(
        context, "phi", false, false, "the f of Q's minimum", "the fastest rotation",
        [&](const std::string& shape, double D, const std::vector<double>& frequencies) -> std::pair<double, double> {
            if (frequencies.size() < 2) return {-1, -1};
            for (const DropRise& drop_rise : context.summary.curves)
                if (drop_rise.shape == shape && same_value(drop_rise.orifice_mm, D) &&
                    std::count_if(frequencies.begin(), frequencies.end(),
                                  [&](double f) { return same_value(f, drop_rise.f_min); }))
                    return {drop_rise.f_min, frequencies.back()};
            return {-1, -1};
        });
}

Judgement orifice_ozz_drops(const Context& context) {
    return orifice_shift(context, "O_zz", false, true, "f = 0", "the slowest rotation",
                         [](const std::string&, double, const std::vector<double>& frequencies) {
                             return rest_and_slowest(frequencies);
                         });
}

// f = 0 and the rotating profile of Fig. 10 (0.32 Hz, else the slowest) of a (shape, D).
std::pair<const AeffCurve*, const AeffCurve*> rest_and_rotating(const Context& context, const std::string& shape,
                                                                double D) {
    return {resting_profile(context.summary.aeff, shape, D),
            rotating_profile(context.summary.aeff, shape, D, kFigure10RotationHz, true)};
}

// Two profiles compare only at one Δt; otherwise the pair is named in `skipped` with both.
bool comparable(const AeffCurve& rest, const AeffCurve& rotating, const std::string& name, std::string& skipped) {
    if (rest.interval_s && rotating.interval_s && *rest.interval_s == *rotating.interval_s) return true;
    const auto text = [](const std::optional<double>& dt) {
        return dt ? interval_text(*dt) : std::string("unrecorded");
    };
    list_item(skipped, name + " (Δt " + text(rest.interval_s) + " at f = 0, " + text(rotating.interval_s) + " at " +
                           number_text(rotating.point.rotation_hz) + " Hz)");
    return false;
}

// The skipped pairs after a judgement's value.
void add_skipped(Judgement& judgement, const std::string& skipped) {
    if (!skipped.empty()) judgement.value += "; not compared, profiles at different Δt: " + skipped;
}

Judgement orifice_orr_rises(const Context& context) {
    return orifice_shift(context, "O_rr", false, false, "f = 0", "the slowest rotation",
                         [](const std::string&, double, const std::vector<double>& frequencies) {
                             return rest_and_slowest(frequencies);
                         });
}

Judgement acceleration_region_shrinks(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "area = integral of |a_eff/g| over z/D (trapezoids over each run's bins), mean and standard error over "
        "seeds (one seed: no error, the database stores none per run); for each rod (shape, D) with profiles at "
        "f = 0 and under rotation (0.32 Hz, else the slowest) at the same Δt, agrees if the rotating area is "
        "smaller by more than 2 σ; majority";
    Tally tally;
    std::string skipped;
    std::set<std::pair<std::string, double>> groups;
    for (const AeffCurve& a : context.summary.aeff)
        if (context.is_rod(a.point.shape)) groups.insert({a.point.shape, a.point.orifice_mm});
    for (const auto& [shape, D] : groups) {
        const auto [rest, rotating] = rest_and_rotating(context, shape, D);
        if (!rest || !rotating || !comparable(*rest, *rotating, shape + ", D = " + number_text(D), skipped)) continue;
        const Measured change = difference(measured(rotating->area), measured(rest->area));
        const Side where = side(change, 0.0);
        tally.add(where == Side::below   ? Outcome::agrees
                  : where == Side::above ? Outcome::disagrees
                                         : Outcome::unresolved,
                  shape + ", D = " + number_text(D) + ": " + pm_text(measured(rest->area), 3) + " → " +
                      pm_text(measured(rotating->area), 3) + " (" + number_text(rotating->point.rotation_hz) +
                      " Hz), " + sigma_text(change));
    }
    judgement = tally.majority_of(judgement, "no rod a_eff profiles at f = 0 and under rotation at the same Δt");
    add_skipped(judgement, skipped);
    return judgement;
}

Judgement funnel_to_mass_flow(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "mass-flow index = phi-weighted mean |V_z| near the wall (r > 0.6 R) / near the axis (r < 0.3 R) for "
        "R/2 < z < 1.5 R in the middle CG frame (0: funnel, 1: mass flow); agrees if, for more than half of the "
        "(shape, D) with CG files at f = 0 and f > 0, the fastest rotation has the larger index. The maps are "
        "of one run (the lowest seed): the index carries no error, so this verdict reads the flow pattern, "
        "not a difference beyond 2 σ";
    std::map<std::pair<std::string, double>, std::map<double, double>> groups;
    for (const MassFlowIndex& m : context.fields.mass_flow)
        groups[{m.point.shape, m.point.orifice_mm}][m.point.rotation_hz] = m.index;
    Vote vote;
    for (const auto& [key, by_f] : groups) {
        if (by_f.size() < 2 || !same_value(by_f.begin()->first, 0.0)) continue;
        const double rest = by_f.begin()->second, fast = by_f.rbegin()->second;
        vote.add(fast > rest, key.first + ", D = " + number_text(key.second) + ": " + fixed(rest, 2) + " → " +
                                  fixed(fast, 2) + " (" + number_text(by_f.rbegin()->first) + " Hz)");
    }
    return vote.judge(judgement, "needs CG field files (artifact 'cg_fields') at f = 0 and f > 0");
}

// The spheres' a_eff changes less under rotation than the rods' (Fig. 10 inset).
Judgement aeff_change_smaller_for_spheres(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "relative change of the area under |a_eff/g| between f = 0 and the rotating profile of Fig. 10, "
        "(A_rot - A_0) / A_0 with its error from the seeds' areas, at the same Δt; agrees if the mean |change| of the "
        "spheres' (D) "
        "is below that of the rods' (shape, D) by more than 2 σ, disagrees if above by 2 σ; needs both, and two "
        "seeds for an error";
    std::vector<Measured> spheres, rods;
    std::string skipped;
    std::set<std::pair<std::string, double>> groups;
    for (const AeffCurve& a : context.summary.aeff) groups.insert({a.point.shape, a.point.orifice_mm});
    for (const auto& [shape, D] : groups) {
        const auto [rest, rotating] = rest_and_rotating(context, shape, D);
        if (!rest || !rotating || !(rest->area.mean > 0) ||
            !comparable(*rest, *rotating, shape + ", D = " + number_text(D), skipped))
            continue;
        Measured change = minus_one(measured(ratio(rotating->area, rest->area)));
        change.value = std::abs(change.value);
        (context.is_sphere(shape) ? spheres : rods).push_back(change);
    }
    if (spheres.empty() || rods.empty()) {
        judgement.value = "needs a_eff profiles at f = 0 and under rotation, at the same Δt, of spheres and of rods";
        add_skipped(judgement, skipped);
        return judgement;
    }
    const auto mean = [](const std::vector<Measured>& v) {
        Measured measured{0, 0};
        for (const Measured& x : v) measured.value += x.value, measured.error += x.error * x.error;
        return Measured{measured.value / v.size(), std::sqrt(measured.error) / v.size()};
    };
    const Measured ms = mean(spheres), mr = mean(rods), gap = difference(ms, mr);
    judgement.value = "spheres " + pm_percent(ms) + " (" + std::to_string(spheres.size()) + "), rods " +
                      pm_percent(mr) + " (" + std::to_string(rods.size()) + "), " + sigma_text(gap);
    add_skipped(judgement, skipped);
    const Side where = side(gap, 0.0);
    judgement.verdict = where == Side::below   ? Verdict::agrees
                        : where == Side::above ? Verdict::disagrees
                                               : Verdict::not_enough_data;
    return judgement;
}

// Rod (shape, D) groups with orifice data of `quantity` at f = 0 and at least two rotations.
std::vector<std::tuple<std::string, double, std::vector<double>>> rod_curves_of(const Context& context,
                                                                                const std::string& quantity) {
    std::vector<std::tuple<std::string, double, std::vector<double>>> out;
    for (const auto& [shape, D] : rod_orifice_groups(context)) {
        const auto fs = orifice_frequencies(context, shape, D, quantity);
        if (fs.size() >= 3 && same_value(fs.front(), 0.0)) out.emplace_back(shape, D, fs);
    }
    return out;
}

Judgement orifice_s_drops_then_rises(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "rod (shape, D) with <S> at f = 0 and at least two rotations: the smallest rotating <S> below <S>(0) and "
        "<S> at the fastest rotation above that smallest, each by more than 2 σ of the combined standard errors "
        "over seeds (one run: no error); the minimum at the fastest rotation disagrees; majority. Beside each <S>: "
        "what S reads for random orientations at the region's grain count (the estimator's floor, not 1/3)";
    Tally tally;
    for (const auto& [shape, D, fs] : rod_curves_of(context, "S")) {
        const Measured s0 = measured(*orifice_value(context, shape, D, 0.0, "S"));
        double f_low = fs[1];
        for (std::size_t k = 1; k < fs.size(); ++k)
            if (orifice_value(context, shape, D, fs[k], "S")->mean < orifice_value(context, shape, D, f_low, "S")->mean)
                f_low = fs[k];
        const Measured low = measured(*orifice_value(context, shape, D, f_low, "S")),
                       top = measured(*orifice_value(context, shape, D, fs.back(), "S"));
        std::string item = shape + ", D = " + number_text(D) + ": " + pm_text(s0, 3) + " (0 Hz) → " + pm_text(low, 3) +
                           " (" + number_text(f_low) + " Hz) → " + pm_text(top, 3) + " (" + number_text(fs.back()) +
                           " Hz)";
        if (const SeedMean* phi = orifice_value(context, shape, D, f_low, "phi");
            phi && context.summary.data.shape(shape))
            item += "; random orientations read " +
                    fixed(random_orientation_order(phi->mean, D, *context.summary.data.shape(shape)), 3);
        if (same_value(f_low, fs.back())) { tally.add(Outcome::disagrees, item + " (minimum at the fastest)"); continue; }
        const Side drop = side(difference(low, s0), 0.0), rise = side(difference(top, low), 0.0);
        const Outcome outcome = drop == Side::above || rise == Side::below   ? Outcome::disagrees
                                : drop == Side::below && rise == Side::above ? Outcome::agrees
                                                                             : Outcome::unresolved;
        tally.add(outcome, item);
    }
    return tally.majority_of(judgement, "no rod <S> at f = 0 and two or more rotations");
}

// Pearson correlation of two equally long lists (0 when either is constant).
double correlation(const std::vector<double>& a, const std::vector<double>& b) {
    double ma = 0, mb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
    ma /= a.size(), mb /= b.size();
    double ab = 0, aa = 0, bb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) ab += (a[i] - ma) * (b[i] - mb), aa += (a[i] - ma) * (a[i] - ma), bb += (b[i] - mb) * (b[i] - mb);
    return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0.0;
}

Judgement orifice_pk_follows_q(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "<p_k> = -Tr<sigma_k> >= 0; rod (shape, D) with <p_k> and Q at three or more common f: the correlation of "
        "<p_k>(f) with Q(f) over those f; it counts only where every <p_k> has an error (two seeds: one run's "
        "orifice averages carry none) and <p_k> varies by more than 2 σ over f; agrees if positive, majority";
    Tally tally;
    for (const auto& [shape, D] : rod_orifice_groups(context)) {
        std::vector<double> pk, q;
        bool errors = true;
        Measured low{INFINITY, NAN}, high{-INFINITY, NAN};
        for (double f : orifice_frequencies(context, shape, D, "p_k"))
            if (const FlowPoint* point = context.summary.point(shape, D, f); point && point->q_kg_s.valid()) {
                const Measured m = measured(*orifice_value(context, shape, D, f, "p_k"));
                pk.push_back(m.value), q.push_back(point->q_kg_s.mean);
                errors = errors && m.has_error();
                if (m.value < low.value) low = m;
                if (m.value > high.value) high = m;
            }
        if (pk.size() < 3) continue;
        const double r = correlation(pk, q);
        const bool varies = errors && side(difference(high, low), 0.0) == Side::above;
        tally.add(!varies ? Outcome::unresolved
                  : r > 0 ? Outcome::agrees
                          : Outcome::disagrees,
                  shape + ", D = " + number_text(D) + ": r = " + fixed(r, 2) + " (" + std::to_string(pk.size()) + " f" +
                      (errors ? "" : ", no error") + ")");
    }
    return tally.majority_of(judgement, "no rod (shape, D) with <p_k> and Q at three frequencies");
}

Judgement orifice_ott_low_and_growing(const Context& context) {
    Judgement judgement;
    judgement.rule =
        "rod (shape, D) with orifice averages at f = 0 and under rotation: <O_tt>(0) below <O_zz>(0) (low) and "
        "<O_tt> at the fastest rotation above <O_tt>(0), each by more than 2 σ of the combined standard errors "
        "over seeds (one run: no error); majority";
    Tally tally;
    for (const auto& [shape, D] : rod_orifice_groups(context)) {
        const auto fs = orifice_frequencies(context, shape, D, "O_tt");
        if (fs.size() < 2 || !same_value(fs.front(), 0.0)) continue;
        const SeedMean* zz = orifice_value(context, shape, D, 0.0, "O_zz");
        if (!zz) continue;
        const Measured t0 = measured(*orifice_value(context, shape, D, 0.0, "O_tt")),
                       top = measured(*orifice_value(context, shape, D, fs.back(), "O_tt"));
        const Side low = side(difference(t0, measured(*zz)), 0.0), grows = side(difference(top, t0), 0.0);
        const Outcome outcome = low == Side::above || grows == Side::below   ? Outcome::disagrees
                                : low == Side::below && grows == Side::above ? Outcome::agrees
                                                                             : Outcome::unresolved;
        tally.add(outcome, shape + ", D = " + number_text(D) + ": O_tt " + pm_text(t0, 3) + " → " + pm_text(top, 3) +
                               " (" + number_text(fs.back()) + " Hz), O_zz(0) " + pm_text(measured(*zz), 3));
    }
    return tally.majority_of(judgement, "no rod orifice averages at f = 0 and under rotation");
}

Judgement flat_top_surface(const Context& context) {
    const double flat = context.number("tolerance", 0.05);
    Judgement judgement;
    judgement.rule =
        "top surface from the maps' middle frame: the height where phi falls through 0.25; depression = mean "
        "height at 0.6 R < r < 0.9 R minus that at r < 0.3 R, over R. Agrees if, for more than half of the "
        "(shape, D, f > 0) with a surface at f = 0 too, |depression| is below that at f = 0 or below " +
        number_text(flat) + ". One run (the lowest seed) per map: no error, the verdict reads the surface's shape";
    std::map<std::pair<std::string, double>, std::map<double, double>> groups;
    for (const SurfaceShape& s : context.fields.surfaces)
        groups[{s.point.shape, s.point.orifice_mm}][s.point.rotation_hz] = s.depression_over_r;
    Vote vote;  // a case per rotating f, listed per (shape, D)
    for (const auto& [key, by_f] : groups) {
        if (by_f.size() < 2 || !same_value(by_f.begin()->first, 0.0)) continue;
        const double rest = std::abs(by_f.begin()->second);
        std::string item = key.first + ", D = " + number_text(key.second) + ": " + fixed(by_f.begin()->second, 3);
        for (auto it = std::next(by_f.begin()); it != by_f.end(); ++it) {
            vote.count(std::abs(it->second) < rest || std::abs(it->second) < flat);
            item += " → " + fixed(it->second, 3) + " (" + number_text(it->first) + " Hz)";
        }
        vote.list(item);
    }
    return vote.judge(judgement, "needs field maps (CG or run files) at f = 0 and f > 0");
}

}  // namespace

void add_field_rules(std::map<std::string, Rule>& rules) {
    rules["orifice_vz_drops"] = orifice_vz_drops;
    rules["orifice_phi_rises_at_larger_f"] = orifice_phi_rises;
    rules["orifice_ozz_drops"] = orifice_ozz_drops;
    rules["orifice_orr_rises"] = orifice_orr_rises;
    rules["orifice_s_drops_then_rises"] = orifice_s_drops_then_rises;
    rules["orifice_pk_follows_q"] = orifice_pk_follows_q;
    rules["orifice_ott_low_and_growing"] = orifice_ott_low_and_growing;
    rules["acceleration_region_shrinks"] = acceleration_region_shrinks;
    rules["aeff_change_smaller_for_spheres"] = aeff_change_smaller_for_spheres;
    rules["funnel_to_mass_flow"] = funnel_to_mass_flow;
    rules["flat_top_surface"] = flat_top_surface;
}

}  // namespace silo::reports::claim_rules
