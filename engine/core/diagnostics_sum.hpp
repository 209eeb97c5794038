// The diagnostics of a run as a sum over its particles, written once for both backends: one
// particle's share, and the sum of two partial results. Each backend sums in a fixed order (the
// CPU over fixed blocks of particles, then the blocks in order; the GPU over a fixed tree), so a
// backend's figures do not depend on its thread count.
#pragma once

#include "engine/core/run_params.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/core/state_view.hpp"

namespace silo {

SILO_HD void add_particle_diagnostics(Diagnostics& d, const ParticleView& p, const NeighborView& nb,
                                      const RunParams* runs, int i) {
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
    for (int k = 0; k < nb.count[i]; ++k) d.pair_contacts += nb.pair_overlap[slot_of(nb, i, k)] > 0.0;
}

SILO_HD void add_diagnostics(Diagnostics& a, const Diagnostics& b) {
    a.kinetic_translational += b.kinetic_translational;
    a.kinetic_rotational += b.kinetic_rotational;
    a.max_overlap = larger(a.max_overlap, b.max_overlap);
    a.max_overlap_ratio = larger(a.max_overlap_ratio, b.max_overlap_ratio);
    a.max_height = larger(a.max_height, b.max_height);
    a.active += b.active;
    a.exited += b.exited;
    a.pair_contacts += b.pair_contacts;
    a.finite = a.finite && b.finite;
}

}  // namespace silo
