// Batched ensembles: several independent runs in one SimState, so one GPU works on all of them
// at once. Each run keeps its own RunParams (walls, rotation, shape); the runs sit side by side
// in the shared cell grid (grid_offset), so no neighbour list ever crosses from one to another.
#pragma once

#include <vector>

#include "engine/core/sim_state.hpp"

namespace silo {

// Concatenates single-run states (same dt and step; shapes may differ: the batch takes the
// largest skin). Their neighbour lists and histories are carried over with shifted indices.
SimState make_batch(const std::vector<SimState>& runs);

// The k-th run of a batch as a single-run state (indices shifted back).
SimState extract_run(const SimState& batch, int k);

}  // namespace silo
