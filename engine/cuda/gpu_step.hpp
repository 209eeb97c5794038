// What the GPU's step does beyond the shared step kernels (engine/core/step_kernels.hpp), as
// SILO_HD functions over them: its particle pass (the end of one step and the start of the next
// together). Plain C++ so that a host test can
// run the GPU's schedule and check its bits against the CPU backend's on any machine.
#pragma once

#include "engine/core/step_kernels.hpp"

namespace silo {

// finish_step (with the kick) of one step and begin_step of the next, for a pass that does both
// (the GPU's particle pass): the same arithmetic, the same final state once the last step of the
// stretch is a finish_step. i's motion is loaded before anything of the step is stored:
// begin_step's loads would otherwise wait for finish_step's stores (the arrays might alias), one
// more round trip to memory in the step's longest chain. Not stored, because the next pass
// overwrites them before anything reads them: the angular velocity and momenta between the two
// halves, and the forces and torques (read only by the begin_step that starts a stretch of steps
// and by checkpoints, both after a finish_step; a removed particle's are kept by begin_motion):
// 48 bytes a particle-step fewer. (The largest overlap is still stored: without that store ptxas
// spills 20 bytes in the persistent kernel, nvcc 13.)
SILO_HD void finish_and_begin(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int i, double dt,
                              std::int64_t next_step) {
    if (!is_active_particle(p, i)) {
        p.max_overlap[i] = 0.0;
        p.displacement2[i] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    const ForceSum f = gather_forces(p, nb, rp, i, p.x[i]);
    Motion m = load_motion(p, i);
    p.max_overlap[i] = f.max_overlap;
    half_kick(m.v, m.L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * dt);
    begin_motion(p, rp, i, m, f.F, f.T, dt, next_step);
}

}  // namespace silo
