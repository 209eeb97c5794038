// The diagnostics of a run as a sum over its particles, written once for both backends: one
// particle's share here, the sum of two partial results (add_diagnostics) beside Diagnostics in
// sim_state.hpp. Each backend sums in a fixed order (the CPU over fixed blocks of particles, then
// the blocks in order; the GPU over a fixed tree), so its figures do not depend on its thread
// count.
#pragma once

#include "engine/core/run_params.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/core/state_view.hpp"

namespace silo {

// Particle i's share; `touching_pairs`: how many of its half-list slots touch in the last
// evaluation (each backend keeps its pair results in its own layout).
SILO_HD void add_particle_diagnostics(Diagnostics& diagnostics, const ParticleView& particles, const RunParams* runs,
                                      int i, int touching_pairs) {
    if (particles.exit_step[i] >= 0) ++diagnostics.exited;
    if (!is_active_particle(particles, i)) return;
    const RunParams& params = runs[particles.run[i]];
    ++diagnostics.active;
    diagnostics.kinetic_translational += 0.5 * params.shape.mass * norm2(particles.v[i]);
    diagnostics.kinetic_rotational += rotational_energy(particles.axis[i], particles.L[i], inertia_of(params));
    diagnostics.max_overlap = larger(diagnostics.max_overlap, particles.max_overlap[i]);
    diagnostics.max_overlap_ratio =
        larger(diagnostics.max_overlap_ratio, particles.max_overlap[i] / (2.0 * params.shape.radius));
    diagnostics.max_height = larger(diagnostics.max_height, particles.x[i].z);
    const double sum = particles.x[i].x + particles.x[i].y + particles.x[i].z + particles.v[i].x + particles.v[i].y +
                       particles.v[i].z + particles.L[i].x + particles.L[i].y + particles.L[i].z;
    if (!(sum - sum == 0.0)) diagnostics.finite = false;  // NaN or Inf: x - x is 0 for every finite x only
    diagnostics.pair_contacts += touching_pairs;
}

}  // namespace silo
