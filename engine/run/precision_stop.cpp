#include "engine/run/precision_stop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/flow_rate.hpp"

namespace silo {

PrecisionEstimate window_error(const PrecisionStop& rule, const std::vector<double>& exit_times, double grain_mass,
                               std::int64_t grains, double now) {
    PrecisionEstimate e;
    analysis::DischargeLog log;
    log.exits.reserve(exit_times.size());
    for (double t : exit_times)
        if (t <= now) log.exits.push_back({t, grain_mass});
    log.end_time = now;
    log.initial_mass = static_cast<double>(grains) * grain_mass;
    analysis::FlowRateOptions o;
    o.clog_gap_threshold = rule.clog_gap_threshold;
    o.start_mass_fraction = rule.start_mass_fraction;
    o.end_mass_fraction = 1.0;  // open: the window closes at the present
    o.blocks = rule.blocks;
    o.min_exits = static_cast<std::size_t>(rule.blocks);
    const analysis::FlowRateResult r = analysis::measure_flow_rate(log, o);
    e.window_begin = r.t_begin;
    e.exits_in_window = static_cast<std::int64_t>(r.exits_in_window);
    if (!r.has_flow_rate || !(r.q_kg_per_s > 0)) return e;
    e.measured = true;
    e.q_kg_per_s = r.q_kg_per_s;
    e.relative_error = r.q_kg_per_s_stderr / r.q_kg_per_s;
    e.bound = e.relative_error;
    return e;
}

double precision_margin(const PrecisionStop& rule) {
    return 1.0 + kPrecisionMarginZ / std::sqrt(2.0 * (rule.blocks - 1));
}

PrecisionEstimate estimate_precision(const PrecisionStop& rule, const std::vector<double>& exit_times,
                                     double grain_mass, std::int64_t grains, double now) {
    PrecisionEstimate e = window_error(rule, exit_times, grain_mass, grains, now);
    if (!e.measured) return e;
    e.bound = e.relative_error * precision_margin(rule);
    e.met = e.exits_in_window >= rule.min_exits && e.bound <= rule.relative_error;
    return e;
}

std::int64_t precision_check_steps(const PrecisionStop& rule, double dt) {
    return std::max<std::int64_t>(1, std::llround(rule.check_interval / dt));
}

bool precision_check_due(const PrecisionStop& rule, double dt, std::int64_t before, std::int64_t after) {
    if (!rule.enabled()) return false;
    const std::int64_t every = precision_check_steps(rule, dt);
    return after / every > before / every;
}

double precision_time_left(const PrecisionStop& rule, const PrecisionEstimate& e, double now) {
    if (!e.measured || e.exits_in_window <= 0 || now <= e.window_begin) return -1.0;
    const double n = static_cast<double>(e.exits_in_window);
    const double ratio = e.bound / rule.relative_error;
    const double needed = std::max(static_cast<double>(rule.min_exits), n * ratio * ratio);
    const double rate = n / (now - e.window_begin);
    return std::max(0.0, (needed - n) / rate);
}

std::string precision_stop_reason(const PrecisionStop& rule, const PrecisionEstimate& e) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "precision: Q to %.2f %% (%.2f %% with the margin) over %lld exits (target %.2f %%, at least %lld)",
                  100.0 * e.relative_error, 100.0 * e.bound, static_cast<long long>(e.exits_in_window),
                  100.0 * rule.relative_error, static_cast<long long>(rule.min_exits));
    return text;
}

}  // namespace silo
