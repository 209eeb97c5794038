#include "reports/claims.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

namespace silo::reports {

// Defined in the file CMake generates from reference/paper_claims.json.
extern const char* const kEmbeddedPaperClaims;

namespace {

struct Judgement {
    std::string value;
    Verdict verdict = Verdict::not_enough_data;
    std::string rule;
};

struct Context {
    const CampaignSummary& s;
    const FieldFigureResult& fields;
    const nlohmann::json& claim;

    double number(const char* key, double fallback) const {
        return claim.contains(key) && claim[key].is_number() ? claim[key].get<double>() : fallback;
    }
    std::pair<double, double> range(double lo, double hi) const {
        if (claim.contains("range") && claim["range"].is_array() && claim["range"].size() == 2)
            return {claim["range"][0].get<double>(), claim["range"][1].get<double>()};
        return {lo, hi};
    }
    bool is_rod(const std::string& shape) const {
        const ShapeInfo* info = s.data.shape(shape);
        return info && !info->is_sphere;
    }
    bool is_sphere(const std::string& shape) const {
        const ShapeInfo* info = s.data.shape(shape);
        return info && info->is_sphere;
    }
};

std::string fixed(double v, int decimals) {
    char b[48];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}
std::string percent(double fraction) { return fixed(100 * fraction, 0) + " %"; }
std::string g4(double v) {
    char b[48];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
}
std::string pm(double v, double e, int decimals) {
    return std::isfinite(e) ? fixed(v, decimals) + " ± " + fixed(e, decimals) : fixed(v, decimals);
}

Verdict majority(int yes, int total) {
    if (total == 0) return Verdict::not_enough_data;
    return 2 * yes > total ? Verdict::agrees : Verdict::disagrees;
}

std::string count_text(int yes, int total, const std::string& what) {
    return std::to_string(yes) + " of " + std::to_string(total) + " " + what;
}

std::vector<const DropRise*> curves_where(const Context& c, const std::function<bool(const DropRise&)>& keep) {
    std::vector<const DropRise*> out;
    for (const DropRise& curve : c.s.curves)
        if (keep(curve)) out.push_back(&curve);
    return out;
}

const ShapeInfo* longest_rod(const Context& c, const std::set<std::string>& among) {
    const ShapeInfo* best = nullptr;
    for (const ShapeInfo& s : c.s.data.shapes)
        if (!s.is_sphere && among.count(s.label) && (!best || s.aspect_ratio > best->aspect_ratio)) best = &s;
    return best;
}

const ShapeInfo* shortest_rod(const Context& c, const std::set<std::string>& among) {
    const ShapeInfo* best = nullptr;
    for (const ShapeInfo& s : c.s.data.shapes)
        if (!s.is_sphere && among.count(s.label) && (!best || s.aspect_ratio < best->aspect_ratio)) best = &s;
    return best;
}

// Mean over a rod shape's curves of a ratio (drop or rise).
std::map<std::string, double> mean_by_shape(const std::vector<const DropRise*>& curves, bool rise) {
    std::map<std::string, std::pair<double, int>> sums;
    for (const DropRise* c : curves) {
        const SeedMean& m = rise ? c->rise : c->drop;
        if (!m.valid()) continue;
        sums[c->shape].first += m.mean;
        ++sums[c->shape].second;
    }
    std::map<std::string, double> out;
    for (const auto& [shape, sum] : sums) out[shape] = sum.first / sum.second;
    return out;
}

const SeedMean* orifice_value(const Context& c, const std::string& shape, double D, double f, const std::string& q) {
    for (const OrificePoint& p : c.s.orifice)
        if (p.shape == shape && same_value(p.orifice_mm, D) && same_value(p.rotation_hz, f))
            if (const auto it = p.quantities.find(q); it != p.quantities.end() && it->second.valid()) return &it->second;
    return nullptr;
}

// Frequencies of a (shape, D) with an orifice value of q, sorted.
std::vector<double> orifice_frequencies(const Context& c, const std::string& shape, double D, const std::string& q) {
    std::vector<double> out;
    for (const OrificePoint& p : c.s.orifice)
        if (p.shape == shape && same_value(p.orifice_mm, D) && p.quantities.count(q)) out.push_back(p.rotation_hz);
    std::sort(out.begin(), out.end());
    return out;
}

// The rod (shape, D) pairs that have orifice averages.
std::set<std::pair<std::string, double>> rod_orifice_groups(const Context& c) {
    std::set<std::pair<std::string, double>> out;
    for (const OrificePoint& p : c.s.orifice)
        if (c.is_rod(p.shape)) out.insert({p.shape, p.orifice_mm});
    return out;
}

// Mean and standard error of a list of fitted parameter values (the error of a single fit
// when there is one value).
std::pair<double, double> mean_and_error(const std::vector<std::pair<double, double>>& values) {
    if (values.empty()) return {NAN, NAN};
    if (values.size() == 1) return values.front();
    double sum = 0;
    for (const auto& [v, e] : values) sum += v;
    const double mean = sum / values.size();
    double squares = 0;
    for (const auto& [v, e] : values) squares += (v - mean) * (v - mean);
    return {mean, std::sqrt(squares / (values.size() - 1) / values.size())};
}

// ---------------------------------------------------------------------------------------------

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
    for (const auto& [shape, m] : means) shapes.insert(shape), j.value += (j.value.empty() ? "" : "; ") + shape + ": " + percent(1 - m);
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
            if (p.shape == d.shape && p.orifice_mm == d.orifice_mm && p.q_kg_s.valid()) ++n;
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
    for (const auto& [shape, m] : means) shapes.insert(shape), j.value += (j.value.empty() ? "" : "; ") + shape + ": " + fixed(m, 2);
    j.verdict = means.at(longest_rod(c, shapes)->label) > means.at(shortest_rod(c, shapes)->label) ? Verdict::agrees
                                                                                                    : Verdict::disagrees;
    return j;
}

Judgement rods_rise_larger_for_smaller_orifices(const Context& c) {
    Judgement j;
    j.rule = "agrees if, for more than half of the rod shapes with two or more orifices, the rise Q(f_top)/Q_min at the "
             "smallest D exceeds that at the largest D";
    int yes = 0, total = 0;
    for (const ShapeInfo& shape : c.s.data.shapes) {
        if (shape.is_sphere) continue;
        const auto list = curves_where(c, [&](const DropRise& d) { return d.shape == shape.label && d.rise.valid(); });
        if (list.size() < 2) continue;
        ++total;
        const bool larger = list.front()->rise.mean > list.back()->rise.mean;  // curves are sorted by D
        yes += larger;
        j.value += (j.value.empty() ? "" : "; ") + shape.label + ": " + fixed(list.front()->rise.mean, 2) + " at " +
                   g4(list.front()->orifice_mm) + " mm, " + fixed(list.back()->rise.mean, 2) + " at " + g4(list.back()->orifice_mm) + " mm";
    }
    if (total == 0) return j.value = "no rod shape with rise data at two orifices", j;
    j.verdict = majority(yes, total);
    return j;
}

Judgement spheres_rise_small_orifices(const Context& c) {
    const double limit = c.number("value", 48);
    const auto [lo, hi] = c.range(1.0, 1.3);
    Judgement j;
    j.rule = "agrees if more than half of the sphere curves with D < " + g4(limit) + " mm have " + g4(lo) +
             " < Q(f_top)/Q(0) <= " + g4(hi);
    int yes = 0, total = 0;
    for (const DropRise& d : c.s.curves) {
        if (!c.is_sphere(d.shape) || d.orifice_mm >= limit) continue;
        const SeedMean r = ratio(d.q_top, d.q0);
        if (!r.valid()) continue;
        ++total;
        yes += r.mean > lo && r.mean <= hi;
        j.value += (j.value.empty() ? "" : "; ") + std::string("D = ") + g4(d.orifice_mm) + " mm: " + fixed(r.mean, 3);
    }
    if (total == 0) return j.value = "no sphere curve with D < " + g4(limit) + " mm", j;
    j.verdict = majority(yes, total);
    return j;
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
            if (p.shape != shape.label || !same_value(p.rotation_hz, 0.0) || p.finished == 0) continue;
            const double x = p.orifice_mm / shape.d_star_mm;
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
        j.value += (j.value.empty() ? "" : "; ") + shape.label + ": " + text;
    }
    if (j.value.empty()) return j.value = "no finished run at f = 0", j;
    j.verdict = counter ? Verdict::disagrees : below && above ? Verdict::agrees : Verdict::not_enough_data;
    return j;
}

Judgement kappa(const Context& c) {
    const double value = c.number("value", 0.084), tol = c.number("tolerance", 0.2);
    Judgement j;
    j.rule = "kappa: mean over the rods' exponential fits Q = A exp(kappa D) (one per shape and f, over the smaller "
             "orifices), error: standard error of that mean. Agrees if within two errors or " + percent(tol) + " of " +
             g4(value) + " /mm";
    std::vector<std::pair<double, double>> values;
    for (const ShapeFits& f : c.s.fits)
        if (c.is_rod(f.shape) && f.exponential.ok) values.emplace_back(f.exponential.parameters[1].value, f.exponential.parameters[1].error);
    if (values.empty()) return j.value = "no exponential fit (needs 3 orifices of a rod at one f)", j;
    const auto [mean, error] = mean_and_error(values);
    j.value = pm(mean, error, 4) + " /mm (" + std::to_string(values.size()) + " fits)";
    const double margin = std::max(std::isfinite(error) ? 2 * error : 0.0, tol * value);
    j.verdict = std::abs(mean - value) <= margin ? Verdict::agrees : Verdict::disagrees;
    // The measured points, when given, have their own kappa: shown for reference.
    std::map<std::pair<std::string, double>, DataSeries> measured;
    for (const ExperimentPoint& e : c.s.experiment)
        if (e.q_g_s > 0) {
            DataSeries& series = measured[{e.shape, e.rotation_hz}];
            series.x.push_back(e.orifice_mm);
            series.y.push_back(e.q_g_s);
        }
    std::vector<std::pair<double, double>> exp_values;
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
        if (fit.ok) exp_values.emplace_back(fit.parameters[1].value, fit.parameters[1].error);
    }
    if (!exp_values.empty()) {
        const auto [em, ee] = mean_and_error(exp_values);
        j.value += "; experiment file: " + pm(em, ee, 4) + " /mm";
    }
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
    int yes = 0, total = 0;
    for (const ShapeFits& f : c.s.fits) {
        if (!c.is_sphere(f.shape) || f.points < 3) continue;
        ++total;
        const bool good = f.beverloo.ok && f.beverloo.parameters[1].value >= k_lo && f.beverloo.parameters[1].value <= k_hi &&
                          f.beverloo.rms_relative_residual <= tol;
        yes += good;
        if (f.beverloo.ok)
            j.value += (j.value.empty() ? "" : "; ") + std::string("f = ") + g4(f.rotation_hz) + ": k = " +
                       pm(f.beverloo.parameters[1].value, f.beverloo.parameters[1].error, 2) + ", rms " +
                       fixed(100 * f.beverloo.rms_relative_residual, 1) + " %";
    }
    if (total == 0) return j.value = "no sphere data at three or more orifices", j;
    j.value = count_text(yes, total, "fits; ") + j.value;
    j.verdict = majority(yes, total);
    return j;
}

// Rod (shape, D) groups compared between two frequencies of their orifice data.
Judgement orifice_shift(const Context& c, const std::string& quantity, bool magnitude, bool expect_lower,
                        const std::string& from_text, const std::string& to_text,
                        const std::function<std::pair<double, double>(const std::string&, double, const std::vector<double>&)>& pick) {
    Judgement j;
    j.rule = "agrees if, for more than half of the rod (shape, D) with orifice averages, " + std::string(magnitude ? "|<" : "<") +
             quantity + (magnitude ? ">|" : ">") + " at " + to_text + (expect_lower ? " is below" : " is above") +
             " its value at " + from_text;
    int yes = 0, total = 0;
    for (const auto& [shape, D] : rod_orifice_groups(c)) {
        const auto fs = orifice_frequencies(c, shape, D, quantity);
        const auto [f_from, f_to] = pick(shape, D, fs);
        if (f_from < 0 || f_to < 0 || same_value(f_from, f_to)) continue;
        const SeedMean* a = orifice_value(c, shape, D, f_from, quantity);
        const SeedMean* b = orifice_value(c, shape, D, f_to, quantity);
        if (!a || !b) continue;
        const double va = magnitude ? std::abs(a->mean) : a->mean, vb = magnitude ? std::abs(b->mean) : b->mean;
        ++total;
        yes += expect_lower ? vb < va : vb > va;
        j.value += (j.value.empty() ? "" : "; ") + shape + ", D = " + g4(D) + ": " + g4(va) + " (" + g4(f_from) + " Hz) → " +
                   g4(vb) + " (" + g4(f_to) + " Hz)";
    }
    if (total == 0) return j.value = "no rod orifice averages at the two frequencies", j;
    j.verdict = majority(yes, total);
    return j;
}

// f = 0 and the slowest rotation with data.
std::pair<double, double> rest_and_slowest(const std::vector<double>& fs) {
    if (fs.size() < 2 || !same_value(fs.front(), 0.0)) return {-1, -1};
    return {fs[0], fs[1]};
}

Judgement orifice_vz_drops(const Context& c) {
    return orifice_shift(c, "v_z", true, true, "f = 0", "the f of Q's minimum (the slowest rotation if Q is lowest at f = 0)",
                         [&](const std::string& shape, double D, const std::vector<double>& fs) -> std::pair<double, double> {
                             if (fs.size() < 2 || !same_value(fs.front(), 0.0)) return {-1, -1};
                             for (const DropRise& d : c.s.curves)
                                 if (d.shape == shape && same_value(d.orifice_mm, D) && d.f_min > 0 &&
                                     std::count_if(fs.begin(), fs.end(), [&](double f) { return same_value(f, d.f_min); }))
                                     return {0.0, d.f_min};
                             return {0.0, fs[1]};
                         });
}

Judgement orifice_phi_rises(const Context& c) {
    return orifice_shift(c, "phi", false, false, "the f of Q's minimum", "the fastest rotation",
                         [&](const std::string& shape, double D, const std::vector<double>& fs) -> std::pair<double, double> {
                             if (fs.size() < 2) return {-1, -1};
                             for (const DropRise& d : c.s.curves)
                                 if (d.shape == shape && same_value(d.orifice_mm, D) &&
                                     std::count_if(fs.begin(), fs.end(), [&](double f) { return same_value(f, d.f_min); }))
                                     return {d.f_min, fs.back()};
                             return {-1, -1};
                         });
}

Judgement orifice_ozz_drops(const Context& c) {
    return orifice_shift(c, "O_zz", false, true, "f = 0", "the slowest rotation",
                         [](const std::string&, double, const std::vector<double>& fs) { return rest_and_slowest(fs); });
}

Judgement orifice_orr_rises(const Context& c) {
    return orifice_shift(c, "O_rr", false, false, "f = 0", "the slowest rotation",
                         [](const std::string&, double, const std::vector<double>& fs) { return rest_and_slowest(fs); });
}

Judgement acceleration_region_shrinks(const Context& c) {
    Judgement j;
    j.rule = "area = integral of |a_eff/g| over z/D (trapezoids over the profile's bins); agrees if, for more than half "
             "of the rod (shape, D) with profiles at f = 0 and under rotation (0.32 Hz, else the slowest), the rotating "
             "area is smaller";
    const auto area = [](const AeffCurve& a) {
        double s = 0;
        for (std::size_t i = 1; i < a.z_over_d.size(); ++i)
            s += 0.5 * (std::abs(a.a_over_g[i]) + std::abs(a.a_over_g[i - 1])) * (a.z_over_d[i] - a.z_over_d[i - 1]);
        return s;
    };
    int yes = 0, total = 0;
    std::set<std::pair<std::string, double>> groups;
    for (const AeffCurve& a : c.s.aeff)
        if (c.is_rod(a.shape)) groups.insert({a.shape, a.orifice_mm});
    for (const auto& [shape, D] : groups) {
        const AeffCurve* rest = nullptr;
        const AeffCurve* rotating = nullptr;
        for (const AeffCurve& a : c.s.aeff) {
            if (a.shape != shape || a.orifice_mm != D) continue;
            if (same_value(a.rotation_hz, 0.0)) rest = &a;
            else if (!rotating || same_value(a.rotation_hz, 0.32) ||
                     (!same_value(rotating->rotation_hz, 0.32) && a.rotation_hz < rotating->rotation_hz))
                rotating = &a;
        }
        if (!rest || !rotating) continue;
        ++total;
        yes += area(*rotating) < area(*rest);
        j.value += (j.value.empty() ? "" : "; ") + shape + ", D = " + g4(D) + ": " + fixed(area(*rest), 2) + " → " +
                   fixed(area(*rotating), 2) + " (" + g4(rotating->rotation_hz) + " Hz)";
    }
    if (total == 0) return j.value = "no rod a_eff profiles at f = 0 and under rotation", j;
    j.verdict = majority(yes, total);
    return j;
}

Judgement funnel_to_mass_flow(const Context& c) {
    Judgement j;
    j.rule = "mass-flow index = phi-weighted mean |V_z| near the wall (r > 0.6 R) / near the axis (r < 0.3 R) for "
             "R/2 < z < 1.5 R in the middle CG frame (0: funnel, 1: mass flow); agrees if, for more than half of the "
             "(shape, D) with CG files at f = 0 and f > 0, the fastest rotation has the larger index";
    std::map<std::pair<std::string, double>, std::map<double, double>> groups;
    for (const MassFlowIndex& m : c.fields.mass_flow) groups[{m.shape, m.orifice_mm}][m.rotation_hz] = m.index;
    int yes = 0, total = 0;
    for (const auto& [key, by_f] : groups) {
        if (by_f.size() < 2 || !same_value(by_f.begin()->first, 0.0)) continue;
        ++total;
        const double rest = by_f.begin()->second, fast = by_f.rbegin()->second;
        yes += fast > rest;
        j.value += (j.value.empty() ? "" : "; ") + key.first + ", D = " + g4(key.second) + ": " + fixed(rest, 2) + " → " +
                   fixed(fast, 2) + " (" + g4(by_f.rbegin()->first) + " Hz)";
    }
    if (total == 0) return j.value = "needs CG field files (artifact 'cg_fields') at f = 0 and f > 0", j;
    j.verdict = majority(yes, total);
    return j;
}

const std::map<std::string, std::function<Judgement(const Context&)>>& judges() {
    static const std::map<std::string, std::function<Judgement(const Context&)>> table = {
        {"rods_drop_up_to_70", rods_drop_up_to_70},
        {"rods_drop_largest_for_longest", rods_drop_largest_for_longest},
        {"rods_minimum_at_016_032", rods_minimum_at},
        {"rods_rise_after_minimum", rods_rise_after_minimum},
        {"rods_rise_larger_for_longer", rods_rise_larger_for_longer},
        {"rods_rise_larger_for_smaller_orifices", rods_rise_larger_for_smaller_orifices},
        {"spheres_rise_small_orifices", spheres_rise_small_orifices},
        {"spheres_weak_dependence_large_orifices", spheres_weak_dependence},
        {"no_stationary_flow_below_5_dstar", no_stationary_flow},
        {"kappa_sim", kappa},
        {"kappa_exp", kappa},
        {"rods_small_orifice_exponent_above_5_2", small_orifice_exponent},
        {"large_orifice_exponent_5_2", large_orifice_exponent},
        {"spheres_beverloo", spheres_beverloo},
        {"orifice_vz_drops", orifice_vz_drops},
        {"orifice_phi_rises_at_larger_f", orifice_phi_rises},
        {"orifice_ozz_drops", orifice_ozz_drops},
        {"orifice_orr_rises", orifice_orr_rises},
        {"acceleration_region_shrinks", acceleration_region_shrinks},
        {"funnel_to_mass_flow", funnel_to_mass_flow},
    };
    return table;
}

std::string text_of(const nlohmann::json& j, const char* key) {
    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

}  // namespace

std::string to_string(Verdict v) {
    switch (v) {
        case Verdict::agrees: return "agrees";
        case Verdict::disagrees: return "disagrees";
        case Verdict::not_enough_data: return "not enough data";
    }
    return "?";
}

const nlohmann::json& builtin_paper_claims() {
    static const nlohmann::json claims = nlohmann::json::parse(kEmbeddedPaperClaims);
    return claims;
}

nlohmann::json read_paper_claims(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read claims file " + path.string());
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("claims") || !j["claims"].is_array())
        throw std::runtime_error(path.string() + ": not a claims file (a JSON object with a 'claims' array)");
    return j;
}

std::vector<ClaimResult> judge_claims(const nlohmann::json& reference, const CampaignSummary& summary,
                                      const FieldFigureResult& fields) {
    std::vector<ClaimResult> out;
    const nlohmann::json sources = reference.value("sources", nlohmann::json::object());
    for (const nlohmann::json& claim : reference.value("claims", nlohmann::json::array())) {
        ClaimResult r;
        r.id = text_of(claim, "id");
        r.statement = text_of(claim, "statement");
        r.published = text_of(claim, "published");
        r.where = text_of(claim, "where");
        const std::string source = text_of(claim, "source");
        if (sources.contains(source)) {
            r.source = text_of(sources[source], "citation");
            if (const std::string url = text_of(sources[source], "url"); !url.empty()) r.source += ", " + url;
        } else {
            r.source = source;
        }
        const auto judge = judges().find(r.id);
        if (judge == judges().end()) {
            r.campaign_value = "";
            r.rule = "no rule is implemented for this claim id (reports/claims.cpp)";
        } else {
            const Judgement j = judge->second(Context{summary, fields, claim});
            r.campaign_value = j.value;
            r.verdict = j.verdict;
            r.rule = j.rule;
        }
        out.push_back(std::move(r));
    }
    return out;
}

}  // namespace silo::reports
