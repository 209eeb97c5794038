// Batched ensembles: several independent runs in one SimState, so one GPU works on all of them
// at once. Each run keeps its own RunParams (walls, rotation, shape); the runs sit side by side
// in the shared cell grid (grid_offset), so no neighbour list ever crosses from one to another.
#pragma once

#include <vector>

#include "engine/core/sim_state.hpp"

namespace silo {

// Concatenates single-run states (same dt; shapes may differ: the batch takes the largest skin).
// Their neighbour lists and histories are carried over with shifted indices. The runs may be at
// different steps: the batch counts from the furthest (step = the largest), each run's offset in
// step_offset, its exit steps shifted into the batch's count.
SimState make_batch(const std::vector<SimState>& runs);

// The k-th run of a batch as a single-run state at its own step (indices and exit steps shifted
// back).
SimState extract_run(const SimState& batch, int k);

// Run k's own step: the batch's step less its offset.
inline std::int64_t own_step(const SimState& batch, int k) {
    return batch.step - (batch.step_offset.empty() ? 0 : batch.step_offset.at(static_cast<std::size_t>(k)));
}

}  // namespace silo
