// Neighbour lists of a state read from a compact checkpoint, which stores only the pairs with a
// tangential history (engine/io/checkpoint.cpp).
#pragma once

#include "engine/core/sim_state.hpp"

namespace silo {

// Rebuilds s's lists from its positions, carrying the stored histories over, while keeping the
// lists' reference (ref_end0/1) and the rebuild counter as they were: the run then rebuilds at
// the same step as it would have without the checkpoint. Until then every end stays within
// skin / 2 of the reference, so within one skin of where it is now, and two particles approach
// by at most twice the skin: lists built now with twice the skin hold every pair that can touch
// before that rebuild. Forces do not depend on the other pairs a list holds (only touching
// slots are added, in partner order), so the run continues bit for bit. A state whose lists
// were never built is left for the backend to build.
void restore_neighbor_lists(SimState& s);

}  // namespace silo
