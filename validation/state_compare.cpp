#include "validation/state_compare.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

namespace silo::validation {
namespace {

template <class T>
std::int64_t differing(const std::vector<T>& a, const std::vector<T>& b) {
    // Different lengths: every entry of the longer one counts.
    const std::size_t n = std::min(a.size(), b.size());
    std::int64_t d = static_cast<std::int64_t>(std::max(a.size(), b.size()) - n);
    for (std::size_t i = 0; i < n; ++i) d += std::memcmp(&a[i], &b[i], sizeof(T)) != 0;
    return d;
}

}  // namespace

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
    add("x", differing(a.x, b.x));
    add("v", differing(a.v, b.v));
    add("q", differing(a.q, b.q));
    add("L", differing(a.L, b.L));
    add("F", differing(a.F, b.F));
    add("T", differing(a.T, b.T));
    add("status", differing(a.status, b.status));
    add("exit_step", differing(a.exit_step, b.exit_step));
    add("exit_velocity", differing(a.exit_velocity, b.exit_velocity));
    add("wall_history", differing(a.wall_history, b.wall_history));
    if (lists) {
        add("rebuilds", a.rebuilds != b.rebuilds);
        add("capacity", a.capacity != b.capacity);
        add("omega", differing(a.omega, b.omega));
        add("axis", differing(a.axis, b.axis));
        add("count", differing(a.count, b.count));
        add("partner", differing(a.partner, b.partner));
        add("history", differing(a.history, b.history));
    }
    if (first) out.first_field = first;
    const std::size_t n = std::min(a.x.size(), b.x.size());
    for (std::size_t i = 0; i < n; ++i) out.max_position = std::max(out.max_position, norm(a.x[i] - b.x[i]));
    return out;
}

std::string describe(const StateDifference& d) {
    if (d.values == 0) return "identical";
    char buf[160];
    std::snprintf(buf, sizeof buf, "%lld values differ, first in %s, positions up to %.2g m",
                  static_cast<long long>(d.values), d.first_field.c_str(), d.max_position);
    return buf;
}

}  // namespace silo::validation
