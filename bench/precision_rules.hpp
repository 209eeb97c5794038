// The stop rules weighed for discharge.precision (docs/decisions/precision-stop-estimate.md), for
// the benches that replay exit sequences through them (precision_replay on recorded discharges,
// precision_synthetic on sequences of known error). Each is a function of the exits up to a check
// instant and of the instant only, as the driver's rule (engine/run/precision_stop.hpp) is; the
// driver's rule itself is the one named "driver".
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "engine/run/precision_stop.hpp"

namespace silo::bench {

// What a rule sees at one check: the window's error now and at earlier instants of the window,
// t_begin + (now - t_begin) 0.8^j, each as the statistical inefficiency error^2 n, which a
// stationary flow keeps constant (so each scales to now as sqrt(g / n_now)).
constexpr int kEarlier = 4;
struct Check {
    double now = 0.0;
    PrecisionEstimate rule;   // the driver's rule
    double g[kEarlier] = {};  // g[0]: now; 0 where unmeasured
};

// A rule: the error it compares with the target at a check (negative: no estimate).
using Bound = std::function<double(const Check&, int blocks)>;

inline std::vector<std::pair<std::string, Bound>> stop_rules() {
    const auto at = [](const Check& c, int j) { return std::sqrt(c.g[j] / c.rule.exits_in_window); };
    const auto sd = [](int blocks) { return 1.0 / std::sqrt(2.0 * (blocks - 1)); };
    const auto margin = [at, sd](double z) {  // the window's error now, z of its own sd above
        return [=](const Check& c, int b) { return c.g[0] > 0 ? at(c, 0) * (1 + z * sd(b)) : -1.0; };
    };
    const auto pooled = [sd](int m, double z) {  // the mean of g over the m latest instants
        return [=](const Check& c, int b) {
            double sum = 0;
            for (int j = 0; j < m; ++j) {
                if (!(c.g[j] > 0)) return -1.0;
                sum += c.g[j];
            }
            return std::sqrt(sum / m / c.rule.exits_in_window) * (1 + z * sd(b));
        };
    };
    const auto persistent = [at](int m) {  // the largest of the m latest, each scaled to now
        return [=](const Check& c, int) {
            double worst = 0;
            for (int j = 0; j < m; ++j) worst = c.g[j] > 0 ? std::max(worst, at(c, j)) : 1e300;
            return c.g[0] > 0 ? worst : -1.0;
        };
    };
    return {{"first_passage", margin(0.0)},
            {"margin_z1", margin(1.0)},
            {"margin_z1.5", margin(1.5)},
            {"margin_z2", margin(2.0)},
            {"pooled4_z0.5", pooled(4, 0.5)},
            {"persist3", persistent(3)},
            {"driver", [](const Check& c, int) { return c.rule.measured ? c.rule.bound : -1.0; }}};
}

inline double inefficiency(const PrecisionEstimate& e) {
    return e.measured ? e.relative_error * e.relative_error * static_cast<double>(e.exits_in_window) : 0.0;
}

// Every check instant of `rule` up to `end_time`, replaying `times` (sorted) as the driver sees
// them: every exit up to the instant.
inline std::vector<Check> checks_of(const PrecisionStop& rule, const std::vector<double>& times, double grain_mass,
                                    std::int64_t grains, double end_time) {
    std::vector<Check> out;
    std::vector<double> so_far;
    std::size_t next = 0;
    const auto count = static_cast<std::int64_t>(std::floor(end_time / rule.check_interval));
    for (std::int64_t k = 1; k <= count; ++k) {
        Check c;
        c.now = static_cast<double>(k) * rule.check_interval;
        while (next < times.size() && times[next] <= c.now) so_far.push_back(times[next++]);
        c.rule = estimate_precision(rule, so_far, grain_mass, grains, c.now);
        c.g[0] = inefficiency(c.rule);
        for (int j = 1; j < kEarlier && c.rule.measured; ++j) {
            const double then = c.rule.window_begin + (c.now - c.rule.window_begin) * std::pow(0.8, j);
            c.g[j] = inefficiency(window_error(rule, so_far, grain_mass, grains, then));
        }
        out.push_back(c);
    }
    return out;
}

// The first check at which `bound` meets `target` with min_exits in the window; null if none.
inline const Check* first_stop(const std::vector<Check>& checks, const Bound& bound, double target,
                               const PrecisionStop& rule) {
    for (const Check& c : checks) {
        const double b = bound(c, rule.blocks);
        if (b >= 0 && b <= target && c.rule.exits_in_window >= rule.min_exits) return &c;
    }
    return nullptr;
}

}  // namespace silo::bench
