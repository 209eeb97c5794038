// Bit-for-bit comparison of two states: how many values differ, in which field first, and the
// largest position difference (to say how far apart they are when they are not the same bits).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "engine/core/sim_state.hpp"

namespace silo::validation {

struct StateDifference {
    std::int64_t values = 0;        // scalars (or list entries) whose bits differ
    std::string first_field;        // the first field with a difference ("" if none)
    double max_position = 0.0;      // largest |x_a - x_b| (m) over particles
};

// How many entries of two arrays differ in their bits; of arrays of different lengths, every entry
// of the longer one beyond the shorter counts too.
template <class T>
std::int64_t differing_values(const std::vector<T>& a, const std::vector<T>& b) {
    const std::size_t common = std::min(a.size(), b.size());
    std::int64_t count = static_cast<std::int64_t>(std::max(a.size(), b.size()) - common);
    for (std::size_t i = 0; i < common; ++i) count += std::memcmp(&a[i], &b[i], sizeof(T)) != 0;
    return count;
}

// Particle fields (x, v, q, L, F, T, status, exits, wall histories) and the step; with
// `lists`, also the neighbour lists, their histories and the counters (the same backend only:
// another backend may size its lists differently).
StateDifference compare_states(const SimState& a, const SimState& b, bool lists);

// "identical" or "3 values differ, first in v, positions up to 1.2e-15 m".
std::string describe(const StateDifference& difference);

}  // namespace silo::validation
