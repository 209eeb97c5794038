#pragma once
// Steady-state discharge rate of one run from its exit log, with the paper's clog exclusion
// (intervals longer than 1 s without an exit are cut out of the elapsed time), a block-averaging
// error bar, and the mean over seeds. Method and defaults: docs/analysis-flow-rate.md.

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace silo::analysis {

// One particle leaving through the orifice (its centre crossing z = 0 inside it).
struct ExitEvent {
    double time;  // s since the discharge started (orifice opened)
    double mass;  // kg
};

// What the measurement needs from a run.
struct DischargeLog {
    std::vector<ExitEvent> exits;  // in any order
    double end_time = 0.0;         // s since the discharge started, when the run stopped
    bool ended_clogged = false;    // the run stopped on a permanent clog
    // Mass in the silo when the orifice opened (N m_p). The window's mass fractions refer to it;
    // 0 means unknown, and they then refer to the total logged mass instead.
    double initial_mass = 0.0;
};

struct FlowRateOptions {
    // An interval with no exit longer than this (s) is a clog: all of it is cut out of the
    // elapsed time. The paper's value.
    double clog_gap_threshold = 1.0;
    // Stationary window: it opens when this fraction of the reference mass has left (skips the
    // start-up transient: flow establishing, bed spinning up under the rotating bottom) ...
    double start_mass_fraction = 0.1;
    // ... and closes when this fraction has left (before the column is low, where the paper sees
    // the flow slow down, f = 0, or the whole bed spin faster, f > 0), or at the run's end.
    double end_mass_fraction = 0.6;
    // Absolute bounds on the window, s since the discharge started; the stricter bound wins.
    double min_start_time = 0.0;
    double max_end_time = std::numeric_limits<double>::infinity();
    // Equal blocks of flowing time for the standard error; >= 2.
    int blocks = 20;
    // Fewer exits than this in the window: no flow rate is measured.
    std::size_t min_exits = 50;
};

// Rules, in order: the run ended clogged -> permanent_clog (even if it flowed before);
// fewer than min_exits exits in the window -> no_flow; some gap excluded -> intermittent;
// otherwise continuous.
enum class FlowClassification { no_flow, intermittent, continuous, permanent_clog };

struct FlowRateResult {
    bool has_flow_rate = false;  // the q_* fields are a measurement; otherwise they are 0
    double q_kg_per_s = 0.0;
    double q_particles_per_s = 0.0;
    double q_kg_per_s_stderr = 0.0;  // block averaging over flowing time
    double q_particles_per_s_stderr = 0.0;
    // (rate in the last half of the blocks - rate in the first half) / q: a stationarity check,
    // its own standard error is about 2 q_kg_per_s_stderr / q_kg_per_s.
    double relative_drift = 0.0;
    double t_begin = 0.0;  // window, s since the discharge started; exits counted in (t_begin, t_end]
    double t_end = 0.0;
    std::size_t exits_in_window = 0;
    double mass_in_window = 0.0;  // kg
    std::size_t excluded_gaps = 0;
    double excluded_time = 0.0;     // s, sum of the excluded gaps
    double flowing_time = 0.0;      // s, (t_end - t_begin) - excluded_time
    double flowing_fraction = 0.0;  // flowing_time / (t_end - t_begin)
    FlowClassification classification = FlowClassification::no_flow;
    std::string note;  // empty unless something was degenerate or suspicious
};

struct SeedAverage {
    double mean_q_kg_per_s = std::numeric_limits<double>::quiet_NaN();
    double stderr_q_kg_per_s = std::numeric_limits<double>::quiet_NaN();  // sample std / sqrt(n)
    double mean_q_particles_per_s = std::numeric_limits<double>::quiet_NaN();
    double stderr_q_particles_per_s = std::numeric_limits<double>::quiet_NaN();
    std::size_t seeds_used = 0;     // runs with has_flow_rate; NaN means: none (mean), fewer than 2 (stderr)
    std::size_t seeds_skipped = 0;  // runs without a flow rate
};

// Throws std::invalid_argument on inconsistent input (negative or non-finite time or mass, an
// exit after end_time) or options (fractions outside [0, 1] or not increasing, blocks < 2, ...).
FlowRateResult measure_flow_rate(const DischargeLog& log, const FlowRateOptions& options = {});

SeedAverage average_over_seeds(const std::vector<FlowRateResult>& runs);

const char* to_string(FlowClassification classification);
std::string to_json(const FlowRateResult& result);
std::string to_json(const SeedAverage& average);  // NaN fields become null

}  // namespace silo::analysis
