// Neighbour lists of a state read from a compact checkpoint, which stores only the pairs with a
// tangential history (engine/io/checkpoint.cpp), or renumbered (engine/protocols/particle_order.cpp):
// backend-neutral, on the host state, whichever backend then steps it.
#pragma once

#include "engine/core/sim_state.hpp"

namespace silo {

// The relative widening of the skin with which the lists are rebuilt at the recovered listing:
// the centres and axes recovered from the ends differ from the listed ones by a few rounding
// errors (about 1e-17 m), far inside this margin (1.5e-9 m for a skin of 1.5 mm), so no pair of
// the listing is lost to a borderline comparison.
constexpr double kRestoreSkinMargin = 1e-6;

// Rebuilds the state's lists as they were built at the last listing, carrying the stored histories over,
// while keeping the lists' reference (ref_end0/1) and the rebuild counter as they were: the run
// then rebuilds at the same step as it would have without the checkpoint. The reference holds
// each particle's ends at that listing, so the lists are built from the centres and axes those
// ends give (and a skin wider by kRestoreSkinMargin), not from where the particles are now: the
// same pairs as the lists of the uninterrupted run, where lists built now would need twice the
// skin to be sure of holding them (every end within skin / 2 of its reference) and would carry
// their extra slots, none of which touch, until the next rebuild. Forces do not depend on the
// pairs a list holds beyond the touching ones (only touching slots are added, in partner order),
// so the run continues bit for bit either way. A state whose lists were never built is left for
// the backend to build.
void restore_neighbor_lists(SimState& state);

}  // namespace silo
