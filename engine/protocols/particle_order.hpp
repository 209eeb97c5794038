// The order of the particles in a state. It changes no physics, only the order in which each
// particle's contacts are summed (the rounding: a renumbered state takes the same steps to
// within rounding, not bit for bit), how close in memory neighbours lie and where the CPU
// backend's contiguous chunks of particles cut the bed (engine/cpu/step_schedule.hpp): the pairs
// across a chunk bound are computed by both chunks and their bodies copied between the threads.
// Both backends step the state in the order it has, so they agree bit for bit on any order.
#pragma once

#include <vector>

#include "engine/core/sim_state.hpp"

namespace silo {

// An order of the particles of each run (runs stay contiguous, in their order) for a bed wider than
// tall: its active particles by slabs one interaction range thick across its longest horizontal
// extent (x or y), within a slab and for the inactive ones (last) in their present order, so that
// each bound between contiguous chunks is a vertical plane. A bed as tall as wide or taller keeps
// its order: a fill numbers its particles upwards (make_fill_gas), which cuts a column by
// horizontal planes already, and sorting it by height slabs was 2-3 % slower on two threads
// (10 000 spheres; docs/decisions/cpu-backend-speed.md). order[k] is the present index of the
// particle that becomes particle k; a pure function of the state.
std::vector<int> slab_order(const SimState& state);

// Renumbers the particles: particle k becomes the present particle order[k], with everything it
// carries (motion, walls' histories, exit) and its neighbour lists, whose pairs keep their
// tangential histories (a pair whose lower index changes side has its history, that of the
// lower-indexed body relative to the other, negated). The lists are rebuilt from the last
// listing (restore_neighbor_lists), so the run rebuilds them at the same step as before.
void renumber_particles(SimState& state, const std::vector<int>& order);

}  // namespace silo
