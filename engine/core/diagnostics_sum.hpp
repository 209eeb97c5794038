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
SILO_HD void add_particle_diagnostics(Diagnostics& d, const ParticleView& p, const RunParams* runs, int i,
                                      int touching_pairs) {
    if (p.exit_step[i] >= 0) ++d.exited;
    if (!is_active_particle(p, i)) return;
    const RunParams& rp = runs[p.run[i]];
    ++d.active;
    d.kinetic_translational += 0.5 * rp.shape.mass * norm2(p.v[i]);
    d.kinetic_rotational += rotational_energy(p.axis[i], p.L[i], inertia_of(rp));
    d.max_overlap = larger(d.max_overlap, p.max_overlap[i]);
    d.max_overlap_ratio = larger(d.max_overlap_ratio, p.max_overlap[i] / (2.0 * rp.shape.radius));
    d.max_height = larger(d.max_height, p.x[i].z);
    const double sum = p.x[i].x + p.x[i].y + p.x[i].z + p.v[i].x + p.v[i].y + p.v[i].z + p.L[i].x + p.L[i].y + p.L[i].z;
    if (!(sum - sum == 0.0)) d.finite = false;  // NaN or Inf: x - x is 0 for every finite x only
    d.pair_contacts += touching_pairs;
}

}  // namespace silo
