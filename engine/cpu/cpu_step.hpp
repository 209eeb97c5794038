// One time step of the CPU backend, particle by particle, in a single pass over the particles
// where the shared kernels' loop order (engine/core/step_kernels.hpp: a contact pass over all
// particles, then a gather pass) would take two. The arithmetic is that of the shared functions,
// called in the same order on the same values, so the bits are those of step_kernels.hpp (and of
// the GPU):
//   - particle i's own pair slots (partners j > i, ascending) are added to its sums as they are
//     computed, in slot order: the sums the gather would form from the stored results;
//   - each result is stored for the partner, whose gather adds its reverse entries in owner order;
//   - in ascending order, when particle i is reached, every owner k < i has computed its slots,
//     and no later particle reads i's body in this step (a particle reads only partners above
//     it), so i's step can be finished and the next one begun at once.
// With several threads each takes a contiguous chunk of particles (engine/cpu/step_schedule.hpp);
// the slots whose partner lies beyond the owner's chunk ("cross slots") are computed first, in a
// phase of their own before a barrier, and only read in the fused pass.
#pragma once

#include <cstdint>

#include "engine/core/step_kernels.hpp"

namespace silo {

// A pair slot's result as its partner's gather reads it: the force on the lower-index particle,
// the contact point and the overlap, together in one place (one or two cache lines, not three).
// The force and the point are stored only where touching (overlap != 0), as store_pair_outcome.
struct PairResult {
    Vec3 force, point;
    double overlap;
};

inline void store_pair_result(PairResult& r, const ContactOutcome& o) {
    r.overlap = o.overlap;
    if (o.overlap != 0.0) {  // touching, or NaN after a blow-up (it must reach the sums)
        r.force = o.force_on_a;
        r.point = o.point;
    }
}

// A copy of the body the contact laws see (body_of), packed in two cache lines: a partner's body
// is then two lines from memory, not one line from each of four arrays. Written whenever begin_step
// moves the particle.
struct alignas(64) PackedBody {
    BodyState body;
};

inline void pack_body(const ParticleView& p, const RunParams* runs, PackedBody* bodies, int i) {
    bodies[i].body = body_of(p, runs[p.run[i]], i);
}

// pair_contact_update with the packed bodies: the same contact of the same values (partners share
// the owner's run, so a partner's own body_of is the one pair_contact_update forms).
inline ContactOutcome cpu_pair_contact(const ParticleView& p, const PackedBody* bodies, const RunParams* runs, int a,
                                       int b, int run, Vec3& history, double dt) {
    const bool active = is_active_particle(p, a) & is_active_particle(p, b);
    Vec3 h = history;
    ContactOutcome o = particle_contact(runs[run].contact, bodies[a].body, bodies[b].body, h, dt);
    if (!active) {
        h = zero3();
        o = no_contact();
    }
    history = h;
    return o;
}

// The pair of slot `slot` (owner i, partner j), history updated in place, result stored.
inline ContactOutcome cpu_pair_slot(const ParticleView& p, const NeighborView& nb, const PackedBody* bodies,
                                    const RunParams* runs, PairResult* results, int i, int slot, double dt) {
    const ContactOutcome o = cpu_pair_contact(p, bodies, runs, i, nb.partner[slot], p.run[i], nb.history[slot], dt);
    store_pair_result(results[slot], o);
    return o;
}

// The wall slots of particle i that the schedule lists (bit k of `listed`: wall_slot_in_reach at
// the last listing); the others hold no contact until the next listing. `drop_unlisted` on the
// first evaluation after a listing sets those to no contact (drop_wall_slot), as every evaluation
// of wall_forces would find them; later evaluations leave them as they are.
inline void cpu_wall_slots(const ParticleView& p, const RunParams* runs, int i, unsigned listed,
                           bool drop_unlisted, double dt) {
    for (int k = 0; k < kWallSlots; ++k) {
        if (listed & (1u << k)) {
            wall_slot_force(p, runs, i, k, p.run[i], dt);
        } else if (drop_unlisted) {
            drop_wall_slot(p, i, k);
        }
    }
}

// What the fused pass of one particle needs besides the views.
struct FusedStep {
    const RunParams* runs;
    PackedBody* bodies;
    PairResult* results;       // per pair slot (i * capacity + k)
    const unsigned* wall_listed;
    bool drop_unlisted;
    double dt;
    bool kick;                 // false: only evaluate the forces (t = 0)
    bool begin_next;           // begin the next step (index next_step) after finishing this one
    std::int64_t next_step;
};

// How many particles ahead of the one being stepped prefetch_particle looks.
constexpr int kPrefetchAhead = 2;

// Asks the caches for what particle i's step will read first and the hardware prefetchers do not
// foresee: the results of its reverse entries (scattered over the owners' slots) and its
// histories. No effect on any value.
inline void prefetch_particle(const NeighborView& nb, const PairResult* results, int i) {
    const int base = slot_of(nb, i, 0);
    const int reverse_count = nb.reverse_count[i];
    for (int k = 0; k < reverse_count; ++k) __builtin_prefetch(&results[nb.reverse_slot[base + k]]);
    __builtin_prefetch(&nb.history[base]);
    __builtin_prefetch(&nb.history[base] + 2);
}

// Particle i's whole step in one go: its pair slots (partners below chunk_end computed here,
// those beyond read from the cross-slot phase), its walls, the gather of its reverse entries
// (all owners below i are done), walls, gravity, the closing half kick (finish_step), and the
// first half of the next step (begin_step). Returns i's squared end displacement (0 unless begun).
inline double cpu_fused_particle(const ParticleView& p, const NeighborView& nb, const FusedStep& st, int i,
                                 int chunk_end) {
    if (i + kPrefetchAhead < chunk_end) prefetch_particle(nb, st.results, i + kPrefetchAhead);
    const Vec3 x = p.x[i];
    Vec3 F = zero3(), T = zero3();
    double max_ov = 0.0;
    const int count = nb.count[i];
    const int base = slot_of(nb, i, 0);
    for (int k = 0; k < count; ++k) {
        const int slot = base + k;
        if (nb.partner[slot] < chunk_end) {
            const ContactOutcome o = cpu_pair_slot(p, nb, st.bodies, st.runs, st.results, i, slot, st.dt);
            add_entry(x, {o.force_on_a, o.point, o.overlap}, F, T, max_ov);
        } else {
            const PairResult& r = st.results[slot];
            if (r.overlap != 0.0) add_entry(x, {r.force, r.point, r.overlap}, F, T, max_ov);
        }
    }
    cpu_wall_slots(p, st.runs, i, st.wall_listed[i], st.drop_unlisted, st.dt);
    if (is_active_particle(p, i)) {
        const int reverse_count = nb.reverse_count[i];
        for (int k = 0; k < reverse_count; ++k) {
            const PairResult& r = st.results[nb.reverse_slot[base + k]];
            if (r.overlap != 0.0) add_entry(x, {-r.force, r.point, r.overlap}, F, T, max_ov);
        }
        const RunParams& rp = st.runs[p.run[i]];
        const ForceSum f = total_force(rp, F, T, max_ov, gather_walls(p, i, x));
        store_forces(p, i, f);
        if (st.kick) {
            Vec3 v = p.v[i];
            Vec3 L = p.L[i];
            half_kick(v, L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * st.dt);
            p.v[i] = v;
            p.L[i] = L;
            p.omega[i] = angular_velocity(p.axis[i], L, inertia_of(rp));
        }
    } else {
        p.max_overlap[i] = 0.0;
    }
    if (!st.begin_next) return 0.0;
    begin_step(p, st.runs, i, st.dt, st.next_step);
    pack_body(p, st.runs, st.bodies, i);
    return p.displacement2[i];
}

}  // namespace silo
