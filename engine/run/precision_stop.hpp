// The stop on precision of a discharge (discharge.precision, engine/core/config.hpp): Q over the
// run's stationary window so far, measured by the flow-rate analysis itself, and whether its
// block error meets the target. Also the estimate of how long the run has left to meet it,
// for the progress display.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/config.hpp"

namespace silo {

struct PrecisionEstimate {
    bool measured = false;         // the window holds a flow rate
    double relative_error = -1.0;  // block error / Q (-1 when not measured)
    std::int64_t exits_in_window = 0;
    double window_begin = 0.0;  // s since the discharge started
    bool met = false;           // the stop rule holds
};

// exit_times: s since the discharge started, of every grain of the run that has left by now.
PrecisionEstimate estimate_precision(const PrecisionStop& rule, const std::vector<double>& exit_times,
                                     double grain_mass, std::int64_t grains, double now);

// The rule's check interval in steps of dt (at least 1): the driver ends a chunk at each multiple.
std::int64_t precision_check_steps(const PrecisionStop& rule, double dt);

// Whether a multiple of the rule's check interval (in steps) lies in (before, after]: the checks
// fall on steps that do not depend on where a run was paused and resumed.
bool precision_check_due(const PrecisionStop& rule, double dt, std::int64_t before, std::int64_t after);

// Simulated seconds still needed to meet the rule, from the present estimate: the block error
// falls as one over the square root of the window's exits, which arrive at the present rate.
// Negative when there is no estimate yet.
double precision_time_left(const PrecisionStop& rule, const PrecisionEstimate& e, double now);

// "precision: Q to 2.9 % over 1234 exits", the run's stop reason.
std::string precision_stop_reason(const PrecisionStop& rule, const PrecisionEstimate& e);

}  // namespace silo
