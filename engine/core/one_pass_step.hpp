// The one-pass step (the GPU's SILO_CUDA_ONE_PASS=1): each particle computes every contact it is
// in, sums them, kicks and drifts in one pass, so that a step needs one grid barrier instead of
// two and no contact result goes through memory. Shared by the CUDA kernel and the host test
// that checks it against the CPU backend's bits (tests/engine/test_runs.cpp, GpuScheme).
//
// Why it gives the two-pass step's bits: a pair is still computed as particle_contact(lower,
// higher) from the same inputs, by both of its particles; its history is kept twice, in the
// owner's half-list slot and in the partner's reverse entry (copied from the owner's at each list
// build, copy_reverse_history), and both copies see the same updates; and the sum keeps the
// gather's order (half list, reverse list, walls, gravity).
//
// The body state a neighbour's contact reads (x, axis, v, omega, status) is double-buffered: a
// pass reads the view `now` and writes the particle's next state into `next`, the same arrays
// except those five, so no update races a neighbour's contact. Everything else (q, L, forces,
// exit log, lists, histories) has one owner and one copy.
#pragma once

#include "engine/core/step_kernels.hpp"

namespace silo {

// At each list build: reverse entry k of particle j takes the history of the slot it names.
SILO_HD void copy_reverse_history(const NeighborView& nb, int j) {
    for (int k = 0; k < nb.reverse_count[j]; ++k) {
        const int entry = slot_of(nb, j, k);
        nb.reverse_history[entry] = nb.history[nb.reverse_slot[entry]];
    }
}

// The body state of particle i that neighbours read, from one buffer into the other.
SILO_HD void copy_body(const ParticleView& from, const ParticleView& to, int i) {
    to.x[i] = from.x[i];
    to.axis[i] = from.axis[i];
    to.v[i] = from.v[i];
    to.omega[i] = from.omega[i];
    to.status[i] = from.status[i];
}

// Entry k of particle i's contacts in the one-pass step (k < count + reverse_count; `count`: its
// half list's length): half-list slot k (i is body A), else reverse entry k - count (i is body B:
// the owner's body and i's copy of the history). The contact is computed and its history
// updated; with `store` (the last step of a stretch) a half-list slot's result is stored as the
// contact pass would (snapshots and diagnostics read it).
SILO_HD EntryResult own_entry(const ParticleView& now, const NeighborView& nb, const RunParams* runs, int i, int run,
                              int count, int k, double dt, bool store) {
    const bool reverse = k >= count;
    const int row = slot_of(nb, i, reverse ? k - count : k);
    const int slot = reverse ? nb.reverse_slot[row] : row;
    const int a = reverse ? slot_owner(nb, slot) : i;
    const int b = reverse ? i : nb.partner[slot];
    Vec3& history = reverse ? nb.reverse_history[row] : nb.history[slot];
    const ContactOutcome o = pair_contact_update(now, runs, a, b, run, history, dt);
    if (store && !reverse) store_pair_outcome(nb, slot, o);
    return {reverse ? -o.force_on_a : o.force_on_a, o.point, o.overlap};
}

// Particle i's wall slots listed at the last build (wall_listed[i * kWallSlots + k]), summed.
SILO_HD ForceSum own_walls(const ParticleView& now, const RunParams* runs, const std::uint8_t* wall_listed, int i, int run,
                           Vec3 x, double dt, bool store) {
    ForceSum walls{zero3(), zero3(), 0.0};
    for (int k = 0; k < kWallSlots; ++k) {
        if (!wall_listed[i * kWallSlots + k]) continue;  // out of reach until the next build: no contact
        const ContactOutcome o = wall_contact(now, runs, i, k, run, dt);
        if (store) store_wall_outcome(now, i * kWallSlots + k, o);
        add_wall_result(x, o.force_on_a, o.point, o.overlap, walls);
    }
    return walls;
}

// Every contact of particle i, computed by i, in the gather's order: half list, reverse list,
// walls, then gravity.
SILO_HD ForceSum own_contacts(const ParticleView& now, const NeighborView& nb, const RunParams* runs,
                              const std::uint8_t* wall_listed, int i, double dt, bool store) {
    const int run = now.run[i];
    const Vec3 x = now.x[i];
    Vec3 F = zero3(), T = zero3();
    double max_ov = 0.0;
    const int count = nb.count[i];
    const int entries = count + nb.reverse_count[i];
    for (int k = 0; k < entries; ++k) add_entry(x, own_entry(now, nb, runs, i, run, count, k, dt, store), F, T, max_ov);
    return total_force(runs[run], F, T, max_ov, own_walls(now, runs, wall_listed, i, run, x, dt, store));
}

// The rest of particle i's step once its force f is known: the closing half kick and, unless this
// is the `last` step of the stretch, the begin of step `next_step`, written into `next`. The last
// step ends like finish_step: forces stored, no drift, the body copied into `next` (which becomes
// the current buffer). Returns i's squared end displacement (the rebuild test).
SILO_HD double one_pass_finish(const ParticleView& now, const ParticleView& next, const RunParams* runs, int i,
                               const ForceSum& f, double dt, std::int64_t next_step, bool last) {
    const std::uint8_t status = now.status[i];
    if ((status & kActive) == 0) {
        now.max_overlap[i] = 0.0;
        now.displacement2[i] = 0.0;
        // Removed in the last pass (written into `now` only): the other buffer catches up once.
        if (next.status[i] != status) copy_body(now, next, i);
        return 0.0;
    }
    const RunParams& rp = runs[now.run[i]];
    Motion m = load_motion(now, i);
    now.max_overlap[i] = f.max_overlap;
    half_kick(m.v, m.L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * dt);
    next.status[i] = status;
    if (last) {
        store_forces(now, i, f);
        next.x[i] = m.x;
        next.axis[i] = m.axis;
        next.v[i] = m.v;
        next.L[i] = m.L;
        next.omega[i] = angular_velocity(m.axis, m.L, inertia_of(rp));
        return 0.0;
    }
    begin_motion(next, rp, i, m, f.F, f.T, dt, next_step);
    return next.displacement2[i];
}

// One step of particle i: its contacts at step n (`now`), then one_pass_finish.
SILO_HD double one_pass_step(const ParticleView& now, const ParticleView& next, const NeighborView& nb,
                             const RunParams* runs, const std::uint8_t* wall_listed, int i, double dt,
                             std::int64_t next_step, bool last) {
    const ForceSum f = own_contacts(now, nb, runs, wall_listed, i, dt, last);
    return one_pass_finish(now, next, runs, i, f, dt, next_step, last);
}

}  // namespace silo
