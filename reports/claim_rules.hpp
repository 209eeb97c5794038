// What the claim rules share (reports/claims*.cpp): the context a rule sees, its judgement and
// small helpers. Internal to the claims; the interface is reports/claims.hpp.
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "reports/claims.hpp"
#include "reports/figures.hpp"
#include "reports/nematic_baseline.hpp"

namespace silo::reports::claim_rules {

struct Judgement {
    std::string value;
    Verdict verdict = Verdict::not_enough_data;
    std::string rule;
};

struct Context {
    const CampaignSummary& summary;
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
        const ShapeInfo* info = summary.data.shape(shape);
        return info && !info->is_sphere;
    }
    bool is_sphere(const std::string& shape) const {
        const ShapeInfo* info = summary.data.shape(shape);
        return info && info->is_sphere;
    }
};

inline std::string fixed(double v, int decimals) {
    char b[48];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}
inline std::string percent(double fraction) { return fixed(100 * fraction, 0) + " %"; }
inline std::string pm(double value, double error, int decimals) {
    return std::isfinite(error) ? fixed(value, decimals) + " ± " + fixed(error, decimals) : fixed(value, decimals);
}

inline Verdict majority(int yes, int total) {
    if (total == 0) return Verdict::not_enough_data;
    return 2 * yes > total ? Verdict::agrees : Verdict::disagrees;
}

inline std::string count_text(int yes, int total, const std::string& what) {
    return std::to_string(yes) + " of " + std::to_string(total) + " " + what;
}

// Adds one item to a value that lists items, "; " between them.
inline void list_item(std::string& value, const std::string& item) { value += (value.empty() ? "" : "; ") + item; }

// The vote most rules take over the cases that have their data: each case agrees or not and is
// listed in the value; more than half agreeing agrees, no case at all is not enough data.
struct Vote {
    int yes = 0, total = 0;
    std::string cases;

    void count(bool agrees) { ++total, yes += agrees; }
    void list(const std::string& item) { list_item(cases, item); }
    void add(bool agrees, const std::string& item) { count(agrees), list(item); }

    // `judgement` (its rule) with the listed cases and the majority, or `no_case` as the value.
    Judgement judge(Judgement judgement, const std::string& no_case) const {
        if (total == 0) return judgement.value = no_case, judgement;
        judgement.value = cases;
        judgement.verdict = majority(yes, total);
        return judgement;
    }
};

// ------------------------------------------------------------------------------------------------
// Differences judged by their errors. A difference counts only beyond kSigmas of its combined
// error (independent errors added in quadrature); without an error (one seed of a quantity that
// stores none) nothing is resolved, and the rule says so instead of reading the bare numbers.

inline constexpr double kSigmas = 2.0;

// A value with its error (NaN: none).
struct Measured {
    double value = NAN, error = NAN;
    bool has_error() const { return std::isfinite(error); }
};
inline Measured measured(const SeedMean& mean) { return {mean.mean, mean.error ? *mean.error : NAN}; }
inline Measured difference(const Measured& b, const Measured& a) {  // b - a
    return {b.value - a.value, std::hypot(a.error, b.error)};
}
inline Measured minus_one(const Measured& measured) { return {measured.value - 1, measured.error}; }

// Where a value lies against a threshold, given its error.
enum class Side { above, below, within, no_error };
inline Side side(const Measured& measured, double threshold, double sigmas = kSigmas) {
    if (!measured.has_error()) return Side::no_error;
    if (measured.value - threshold > sigmas * measured.error) return Side::above;
    if (threshold - measured.value > sigmas * measured.error) return Side::below;
    return Side::within;
}
// The value in units of its error, for the listing ("2.2 σ").
inline std::string sigma_text(const Measured& measured) {
    if (!measured.has_error()) return "no error";
    if (!(measured.error > 0)) return "exact";
    char b[48];
    std::snprintf(b, sizeof b, "%.1f σ", std::abs(measured.value) / measured.error);
    return b;
}
inline std::string pm_text(const Measured& measured, int decimals) {
    return pm(measured.value, measured.error, decimals);
}
inline std::string pm_percent(const Measured& measured) {
    return measured.has_error() ? fixed(100 * measured.value, 1) + " ± " + fixed(100 * measured.error, 1) + " %"
                                : fixed(100 * measured.value, 1) + " % (no error)";
}

// The outcome of one case of a rule.
enum class Outcome { agrees, disagrees, unresolved };

// Cases with outcomes. The majority is over all cases the rule looks at: more than half must
// agree (or disagree) beyond the errors; cases within the errors vote for neither, so a rule
// whose cases are mostly unresolved says "not enough data".
struct Tally {
    int agree = 0, disagree = 0, unresolved = 0;
    std::string cases;

    int total() const { return agree + disagree + unresolved; }
    void add(Outcome outcome, const std::string& item) {
        (outcome == Outcome::agrees ? agree : outcome == Outcome::disagrees ? disagree : unresolved) += 1;
        list_item(cases, item + (outcome == Outcome::unresolved ? " [unresolved]" : ""));
    }
    std::string counts() const {
        return std::to_string(total()) + (total() == 1 ? " case: " : " cases: ") + std::to_string(agree) + " agree, " +
               std::to_string(disagree) + " disagree, " + std::to_string(unresolved) + " unresolved";
    }
    // A majority over the cases; below `needed` cases, not enough data.
    Judgement majority_of(Judgement judgement, const std::string& no_case, int needed = 1) const {
        if (total() == 0) return judgement.value = no_case, judgement;
        judgement.value = cases + " (" + counts() + ")";
        if (total() < needed) return judgement;
        judgement.verdict = 2 * agree > total()      ? Verdict::agrees
                            : 2 * disagree > total() ? Verdict::disagrees
                                                     : Verdict::not_enough_data;
        return judgement;
    }
    // "Every case": disagrees on one resolved counterexample; agrees once `needed` cases (the
    // paper's count) all agree; short of them, consistent so far (n of N cases).
    Judgement every(Judgement judgement, const std::string& no_case, int needed) const {
        if (total() == 0) return judgement.value = no_case, judgement;
        judgement.value = cases + " (" + counts() + ")";
        if (disagree > 0)
            judgement.verdict = Verdict::disagrees;
        else if (agree >= needed && unresolved == 0)
            judgement.verdict = Verdict::agrees;
        else if (agree > 0)
            judgement.verdict = Verdict::consistent,
            judgement.value += "; consistent (" + std::to_string(agree) + " of " + std::to_string(needed) + " cases)";
        return judgement;
    }
};

// The paper's count of cases for a claim over all of them ("cases" in the reference file).
inline int paper_cases(const Context& context, int fallback) {
    return static_cast<int>(context.number("cases", fallback));
}

inline std::vector<const DropRise*> curves_where(const Context& context,
                                                 const std::function<bool(const DropRise&)>& keep) {
    std::vector<const DropRise*> out;
    for (const DropRise& curve : context.summary.curves)
        if (keep(curve)) out.push_back(&curve);
    return out;
}

inline const ShapeInfo* longest_rod(const Context& context, const std::set<std::string>& among) {
    const ShapeInfo* best = nullptr;
    for (const ShapeInfo& s : context.summary.data.shapes)
        if (!s.is_sphere && among.count(s.label) && (!best || s.aspect_ratio > best->aspect_ratio)) best = &s;
    return best;
}

inline const ShapeInfo* shortest_rod(const Context& context, const std::set<std::string>& among) {
    const ShapeInfo* best = nullptr;
    for (const ShapeInfo& s : context.summary.data.shapes)
        if (!s.is_sphere && among.count(s.label) && (!best || s.aspect_ratio < best->aspect_ratio)) best = &s;
    return best;
}

inline const SeedMean* orifice_value(const Context& context, const std::string& shape, double D, double f,
                                     const std::string& quantity) {
    for (const OrificePoint& point : context.summary.orifice)
        if (point.point.shape == shape && same_value(point.point.orifice_mm, D) &&
            same_value(point.point.rotation_hz, f))
            if (const auto it = point.quantities.find(quantity); it != point.quantities.end() && it->second.valid())
                return &it->second;
    return nullptr;
}

// Frequencies of a (shape, D) with an orifice value of `quantity`, sorted.
inline std::vector<double> orifice_frequencies(const Context& context, const std::string& shape, double D,
                                               const std::string& quantity) {
    std::vector<double> out;
    for (const OrificePoint& point : context.summary.orifice)
        if (point.point.shape == shape && same_value(point.point.orifice_mm, D) && point.quantities.count(quantity))
            out.push_back(point.point.rotation_hz);
    std::sort(out.begin(), out.end());
    return out;
}

// The rod (shape, D) pairs that have orifice averages.
inline std::set<std::pair<std::string, double>> rod_orifice_groups(const Context& context) {
    std::set<std::pair<std::string, double>> out;
    for (const OrificePoint& point : context.summary.orifice)
        if (context.is_rod(point.point.shape)) out.insert({point.point.shape, point.point.orifice_mm});
    return out;
}

// Mean and standard error of a list of fitted parameter values (the error of a single fit
// when there is one value).
inline std::pair<double, double> mean_and_error(const std::vector<std::pair<double, double>>& values) {
    if (values.empty()) return {NAN, NAN};
    if (values.size() == 1) return values.front();
    double sum = 0;
    for (const auto& [v, e] : values) sum += v;
    const double mean = sum / values.size();
    double squares = 0;
    for (const auto& [v, e] : values) squares += (v - mean) * (v - mean);
    return {mean, std::sqrt(squares / (values.size() - 1) / values.size())};
}


using Rule = std::function<Judgement(const Context&)>;

// The rules of each file, by claim id.
void add_flow_rules(std::map<std::string, Rule>& table);
void add_field_rules(std::map<std::string, Rule>& table);
void add_experiment_rules(std::map<std::string, Rule>& table);

}  // namespace silo::reports::claim_rules
