// The stop on precision of a discharge (discharge.precision, engine/core/config.hpp): Q over the
// run's stationary window so far, measured by the flow-rate analysis itself, and whether its
// block error, with a margin for the block error's own uncertainty, meets the target. Also the
// estimate of how long the run has left to meet it, for the progress display. Why a margin and
// its size: docs/decisions/precision-stop-estimate.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/config.hpp"

namespace silo {

struct PrecisionEstimate {
    bool measured = false;         // the window holds a flow rate
    double relative_error = -1.0;  // block error / Q (-1 when not measured)
    double bound = -1.0;           // relative_error with the margin: what the rule compares
    double q_kg_per_s = 0.0;       // Q over the window
    std::int64_t exits_in_window = 0;
    double window_begin = 0.0;  // s since the discharge started
    bool met = false;           // the stop rule holds
};

// A block error estimated from B blocks is itself uncertain by about 1 / sqrt(2 (B - 1)) of it
// (16 % with 20 blocks). Stopping at the first check where the estimate meets the target stops on
// its low fluctuations; the rule asks the estimate to meet the target by this many of its own
// standard deviations. Chosen on synthetic and recorded discharges (the decision record).
inline constexpr double kPrecisionMarginZ = 2.0;

// The factor on the block error the rule compares with the target: 1 + z / sqrt(2 (blocks - 1)).
double precision_margin(const PrecisionStop& rule);

// The window's block error at `now` as the flow-rate analysis measures it, from the exits up to
// `now` (later ones are ignored), without the margin (bound = relative_error) and never met.
PrecisionEstimate window_error(const PrecisionStop& rule, const std::vector<double>& exit_times, double grain_mass,
                               std::int64_t grains, double now);

// exit_times: s since the discharge started, of every grain of the run that has left by now.
// The window's error, and whether the rule holds: bound <= the target with min_exits in the window.
PrecisionEstimate estimate_precision(const PrecisionStop& rule, const std::vector<double>& exit_times,
                                     double grain_mass, std::int64_t grains, double now);

// The rule's check interval in steps of dt (at least 1): the driver ends a chunk at each multiple.
std::int64_t precision_check_steps(const PrecisionStop& rule, double dt);

// Whether a multiple of the rule's check interval (in steps) lies in (before, after]: the checks
// fall on steps that do not depend on where a run was paused and resumed.
bool precision_check_due(const PrecisionStop& rule, double dt, std::int64_t before, std::int64_t after);

// Simulated seconds still needed to meet the rule, from the present estimate: the bound falls as
// one over the square root of the window's exits, which arrive at the present rate.
// Negative when there is no estimate yet.
double precision_time_left(const PrecisionStop& rule, const PrecisionEstimate& e, double now);

// "precision: Q to 2.21 % (2.93 % with the margin) over 1650 exits ...", the run's stop reason.
std::string precision_stop_reason(const PrecisionStop& rule, const PrecisionEstimate& e);

}  // namespace silo
