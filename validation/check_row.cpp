#include "validation/check_row.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace silo::validation {

bool CheckRow::pass() const {
    switch (compare) {
        case Compare::kRelative: return std::fabs(measured / expected - 1.0) <= tolerance;
        case Compare::kAbsolute: return std::fabs(measured - expected) <= tolerance;
        case Compare::kAtMost: return measured <= tolerance;
        case Compare::kBelow: return measured < tolerance;
        case Compare::kAbove: return measured > tolerance;
        case Compare::kSkip: return true;
    }
    return false;
}

std::string CheckRow::status() const {
    if (skipped()) return "skip";
    return pass() ? "pass" : "FAIL";
}

namespace {

std::string number(double v) {
    if (std::isnan(v)) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

std::string short_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

CheckRow make(std::string check, double expected, double measured, double tolerance, Compare compare) {
    CheckRow row;
    row.check = std::move(check);
    row.expected = expected;
    row.measured = measured;
    row.tolerance = tolerance;
    row.compare = compare;
    return row;
}

}  // namespace

std::string CheckRow::tolerance_text() const {
    switch (compare) {
        case Compare::kRelative: return "+-" + short_number(100.0 * tolerance) + " %";
        case Compare::kAbsolute: return "+-" + short_number(tolerance);
        case Compare::kAtMost: return "<= " + short_number(tolerance);
        case Compare::kBelow: return "< " + short_number(tolerance);
        case Compare::kAbove: return "> " + short_number(tolerance);
        case Compare::kSkip: return "";
    }
    return "";
}

CheckRow relative(std::string check, double expected, double measured, double tolerance) {
    return make(std::move(check), expected, measured, tolerance, Compare::kRelative);
}
CheckRow absolute(std::string check, double expected, double measured, double tolerance) {
    return make(std::move(check), expected, measured, tolerance, Compare::kAbsolute);
}
CheckRow at_most(std::string check, double expected, double measured, double limit) {
    return make(std::move(check), expected, measured, limit, Compare::kAtMost);
}
CheckRow below(std::string check, double expected, double measured, double limit) {
    return make(std::move(check), expected, measured, limit, Compare::kBelow);
}
CheckRow above(std::string check, double expected, double measured, double limit) {
    return make(std::move(check), expected, measured, limit, Compare::kAbove);
}
CheckRow skipped(std::string check, std::string why) {
    CheckRow row = make(std::move(check), 0.0, 0.0, 0.0, Compare::kSkip);
    row.note = std::move(why);
    return row;
}

bool all_pass(const Rows& rows) {
    return std::all_of(rows.begin(), rows.end(), [](const CheckRow& row) { return row.pass(); });
}

void append(Rows& to, const Rows& from) { to.insert(to.end(), from.begin(), from.end()); }

std::string format_table(const Rows& rows) {
    std::size_t w = 5;
    for (const CheckRow& r : rows) w = std::max(w, r.check.size());
    std::string out;
    char line[512];
    std::snprintf(line, sizeof line, "%-*s  %13s  %13s  %11s  %s\n", static_cast<int>(w), "check",
                  "expected", "measured", "tolerance", "result");
    out += line;
    out += std::string(w + 2 + 13 + 2 + 13 + 2 + 11 + 2 + 6, '-') + "\n";
    for (const CheckRow& row : rows) {
        if (row.skipped()) {
            std::snprintf(line, sizeof line, "%-*s  %13s  %13s  %11s  skip (%s)\n", static_cast<int>(w),
                          row.check.c_str(), "", "", "", row.note.c_str());
        } else {
            std::snprintf(line, sizeof line, "%-*s  %13s  %13s  %11s  %s%s%s\n", static_cast<int>(w), row.check.c_str(),
                          number(row.expected).c_str(), number(row.measured).c_str(), row.tolerance_text().c_str(),
                          row.status().c_str(), row.note.empty() ? "" : "  ", row.note.c_str());
        }
        out += line;
    }
    return out;
}

}  // namespace silo::validation
