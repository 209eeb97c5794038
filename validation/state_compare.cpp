#include "validation/state_compare.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

namespace silo::validation {

StateDifference compare_states(const SimState& a, const SimState& b, bool lists) {
    StateDifference out;
    // The name is kept as a pointer and copied once at the end: GCC 12 warns (-Wrestrict, a
    // false positive) about a std::string assigned inside this inlined lambda.
    const char* first = nullptr;
    auto add = [&](const char* field, std::int64_t n) {
        if (n > 0 && !first) first = field;
        out.values += n;
    };
    add("size", a.size() != b.size());
    add("step", a.step != b.step);
    add("x", differing_values(a.x, b.x));
    add("v", differing_values(a.v, b.v));
    add("q", differing_values(a.q, b.q));
    add("L", differing_values(a.L, b.L));
    add("F", differing_values(a.F, b.F));
    add("T", differing_values(a.T, b.T));
    add("status", differing_values(a.status, b.status));
    add("exit_step", differing_values(a.exit_step, b.exit_step));
    add("exit_velocity", differing_values(a.exit_velocity, b.exit_velocity));
    add("wall_history", differing_values(a.wall_history, b.wall_history));
    if (lists) {
        add("rebuilds", a.rebuilds != b.rebuilds);
        add("capacity", a.capacity != b.capacity);
        add("omega", differing_values(a.omega, b.omega));
        add("axis", differing_values(a.axis, b.axis));
        add("count", differing_values(a.count, b.count));
        add("partner", differing_values(a.partner, b.partner));
        add("history", differing_values(a.history, b.history));
    }
    if (first) out.first_field = first;
    const std::size_t n = std::min(a.x.size(), b.x.size());
    for (std::size_t i = 0; i < n; ++i) out.max_position = std::max(out.max_position, norm(a.x[i] - b.x[i]));
    return out;
}

std::string describe(const StateDifference& difference) {
    if (difference.values == 0) return "identical";
    char buf[160];
    std::snprintf(buf, sizeof buf, "%lld values differ, first in %s, positions up to %.2g m",
                  static_cast<long long>(difference.values), difference.first_field.c_str(), difference.max_position);
    return buf;
}

}  // namespace silo::validation
