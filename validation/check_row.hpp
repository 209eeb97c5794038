// One line of a validation table: a quantity the engine produced, what theory (or another run)
// says it must be, and the tolerance. The checks of validation/ return these rows; the gtest
// suite asserts that every row passes and `silo selftest` prints them as a table, so the two
// can never check different things.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/core/run_params.hpp"

namespace silo::validation {

// How `measured` is held against `expected` and `tolerance`.
enum class Compare {
    kRelative,  // |measured / expected - 1| <= tolerance
    kAbsolute,  // |measured - expected| <= tolerance
    kAtMost,    // measured <= tolerance (expected: the ideal value, usually 0)
    kBelow,     // measured < tolerance
    kAbove,     // measured > tolerance
    kSkip,      // not run here (note says why); neither passes nor fails
};

struct CheckRow {
    std::string check;  // scenario and quantity, e.g. "sphere-sphere head-on: e"
    double expected = 0.0;  // NaN where only a bound applies (shown as "-")
    double measured = 0.0;
    double tolerance = 0.0;
    Compare compare = Compare::kRelative;
    std::string note;  // why a row was skipped, or what the numbers are

    // NaN (a collision that never separated, say) fails every comparison.
    bool pass() const;
    bool skipped() const { return compare == Compare::kSkip; }
    std::string status() const;          // "pass", "FAIL" or "skip"
    std::string tolerance_text() const;  // "+-1 %", "+-1e-12", "<= 1e-12", ...
};

using Rows = std::vector<CheckRow>;

CheckRow relative(std::string check, double expected, double measured, double tolerance);
CheckRow absolute(std::string check, double expected, double measured, double tolerance);
CheckRow at_most(std::string check, double expected, double measured, double limit);
CheckRow below(std::string check, double expected, double measured, double limit);
CheckRow above(std::string check, double expected, double measured, double limit);
CheckRow skipped(std::string check, std::string why);

// A deliberate fault: applied to the parameters the engine runs with, never to those the
// expectation is computed from. Empty in real use; the tests use it to prove that each check
// can fail.
using Tamper = std::function<void(RunParams&)>;

inline RunParams tampered(RunParams params, const Tamper& tamper) {
    if (tamper) tamper(params);
    return params;
}

bool all_pass(const Rows& rows);
void append(Rows& to, const Rows& from);

// The table: check, expected, measured, tolerance, status; one row per line.
std::string format_table(const Rows& rows);

}  // namespace silo::validation
