// What the GPU's step does beyond the shared step kernels (engine/core/step_kernels.hpp), as
// SILO_HD functions over them: its particle pass (the end of one step and the start of the next
// together). Plain C++ so that a host test can
// run the GPU's schedule and check its bits against the CPU backend's on any machine.
#pragma once

#include "engine/core/step_kernels.hpp"

namespace silo {

// finish_step (with the kick) of one step and begin_step of the next, for a pass that does both
// (the GPU's particle pass): kick_and_begin after the gather. i's motion is loaded before anything
// of the step is stored: begin_step's loads would otherwise wait for finish_step's stores (the
// arrays might alias), one more round trip to memory in the step's longest chain. kick_and_begin
// stores 48 bytes a particle-step fewer than the two halves would. (The largest overlap is still
// stored: without that store ptxas spills 20 bytes in the persistent kernel, nvcc 13.)
SILO_HD void finish_and_begin(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, int i,
                              double dt, std::int64_t next_step) {
    if (!is_active_particle(particles, i)) {
        particles.max_overlap[i] = 0.0;
        particles.displacement2[i] = 0.0;
        return;
    }
    const RunParams& params = runs[particles.run[i]];
    const ForceSum forces = gather_forces(particles, lists, params, i, particles.x[i]);
    kick_and_begin(particles, params, i, forces, load_motion(particles, i), dt, next_step);
}

}  // namespace silo
