// The per-particle bodies of one time step, shared verbatim by the CPU backend (OpenMP loops)
// and the CUDA backend (one thread per particle). A backend only decides how to loop over i.
//
// Order of one step (t -> t + dt):
//   begin_step     half kick with the old forces, drift, exit detection, displacement check
//   [rebuild the neighbour lists if some end moved more than skin / 2]
//   contact_forces every slot of i's half list and i's walls: contact law, history update
//   finish_step    gather those results in fixed order, gravity, second half kick
#pragma once

#include "engine/core/run_params.hpp"
#include "engine/core/state_view.hpp"
#include "engine/physics/particle_contact.hpp"
#include "engine/physics/walls.hpp"

namespace silo {

// The body the contact laws see. (A packed copy of x, axis, v, omega written by each begin_step,
// 571d420, made the GPU's particle pass 5 us slower and the contact pass no faster: removed.)
SILO_HD BodyState body_of(const ParticleView& p, const RunParams& rp, int i) {
    return {p.x[i], p.axis[i], p.v[i], p.omega[i], rp.shape.half_axis, rp.shape.radius};
}

// What a step changes of one particle's motion, loaded together.
struct Motion {
    Vec3 x, v, L;
    Quat q;
    Vec3 axis;
};

SILO_HD Motion load_motion(const ParticleView& p, int i) { return {p.x[i], p.v[i], p.L[i], p.q[i], p.axis[i]}; }

// The first half of the step from i's motion m and the forces F, T of the last evaluation: half
// kick, drift, exit detection, displacement since the lists were built.
SILO_HD void begin_motion(const ParticleView& p, const RunParams& rp, int i, Motion m, Vec3 F, Vec3 T, double dt,
                          std::int64_t next_step) {
    const Inertia I = inertia_of(rp);
    Vec3 v = m.v;
    Vec3 L = m.L;
    half_kick(v, L, F, T, 1.0 / rp.shape.mass, 0.5 * dt);
    Vec3 x = m.x;
    Quat q = m.q;
    const double z_before = x.z;
    // A sphere's orientation enters no force: it is not integrated (saves the rotation's
    // trigonometry on the hot path); its angular momentum still is.
    if (rp.shape.half_axis > 0.0) {
        drift(x, q, v, L, I, dt);
    } else {
        x += dt * v;
    }
    const Vec3 axis = rp.shape.half_axis > 0.0 ? body_axis(q) : m.axis;
    p.x[i] = x;
    p.v[i] = v;
    p.q[i] = q;
    p.L[i] = L;
    p.axis[i] = axis;
    p.omega[i] = angular_velocity(axis, L, I);

    const double ro = rp.silo.orifice_radius;
    if ((p.status[i] & kExited) == 0 && ro > 0.0 && z_before >= 0.0 && x.z < 0.0 &&
        x.x * x.x + x.y * x.y < ro * ro) {
        p.status[i] |= kExited;
        p.exit_step[i] = next_step;
        p.exit_velocity[i] = v;
    }
    if ((p.status[i] & kExited) != 0 && x.z < -rp.removal_depth) {
        p.status[i] = kExited;  // no longer active: dropped from every loop
        p.displacement2[i] = 0.0;
        return;
    }
    Vec3 e0, e1;
    end_points(x, axis, rp.shape.half_axis, e0, e1);
    p.displacement2[i] = fmax(norm2(e0 - p.ref_end0[i]), norm2(e1 - p.ref_end1[i]));
}

// First half of the step. `next_step` is the index of the step being completed (its end time is
// next_step * dt), recorded as the exit step of particles whose centre crosses z = 0 inside the
// orifice.
SILO_HD void begin_step(const ParticleView& p, const RunParams* runs, int i, double dt,
                        std::int64_t next_step) {
    if (!is_active_particle(p, i)) {
        p.displacement2[i] = 0.0;
        return;
    }
    begin_motion(p, runs[p.run[i]], i, load_motion(p, i), p.F[i], p.T[i], dt, next_step);
}

// The results of slot `slot`. Most slots of a list with a skin are not touching (about 4 in 5
// in a packing of rods): their results are only the overlap 0, and the gather below reads
// nothing else of them. That halves the memory traffic of a step; the sums are the same bits
// (adding +0.0 to a sum that starts at +0.0 never changes it).
// The torques are the gather's (torque_about, with i's centre, which has not moved since the
// contact pass): the contact pass's chain is two cross products shorter.
SILO_HD void store_pair_outcome(const NeighborView& nb, int slot, const ContactOutcome& o) {
    nb.pair_overlap[slot] = o.overlap;
    if (o.overlap != 0.0) {  // touching, or NaN after a blow-up (it must reach the sums)
        nb.pair_force[slot] = o.force_on_a;
        nb.pair_point[slot] = o.point;
    }
}

// Contact force of the pair (i, j) kept in slot `slot` of i's half list. Partners always belong
// to i's run (the list build skips other runs), so both bodies take i's run parameters.
SILO_HD void pair_force(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int i, int j,
                        int slot, double dt) {
    ContactOutcome o;
    if (is_active_particle(p, i) && is_active_particle(p, j)) {
        const RunParams& rp = runs[p.run[i]];
        o = particle_contact(rp.contact, body_of(p, rp, i), body_of(p, rp, j), nb.history[slot], dt);
    } else {
        nb.history[slot] = zero3();
        o = no_contact();
    }
    store_pair_outcome(nb, slot, o);
}

// Contact force of slot k of particle i's half list (k < count[i]).
SILO_HD void pair_force_slot(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                             int i, int k, double dt) {
    const int slot = slot_of(nb, i, k);
    pair_force(p, nb, runs, i, nb.partner[slot], slot, dt);
}

// The results of wall slot w = i * kWallSlots + k, stored like a pair slot's (store_pair_outcome).
SILO_HD void store_wall_outcome(const ParticleView& p, int w, const ContactOutcome& o) {
    p.wall_overlap[w] = o.overlap;
    if (o.overlap != 0.0) {
        p.wall_force[w] = o.force_on_a;
        p.wall_point[w] = o.point;
    }
}

// Wall slot k (WallSlot) of particle i. Walls need only the positions after begin_step, like the
// pairs, so they belong to the contact pass: a GPU runs each slot as an entry of its own, in
// parallel with the pair slots (five in series were the longest chain of the pass). An inactive
// particle's slots hold no contact; their histories are kept. A call on the GPU (SILO_HD_COLD):
// inlined, the wall geometry's registers count against the pair contact's in the same kernel.
SILO_HD_COLD void wall_slot_force(const ParticleView& p, const RunParams* runs, int i, int k, double dt) {
    const int w = i * kWallSlots + k;
    if (!is_active_particle(p, i)) {
        p.wall_overlap[w] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    store_wall_outcome(p, w, wall_slot_contact(rp.contact, rp.silo, body_of(p, rp, i), (p.status[i] & kExited) != 0, k,
                                               p.wall_history[w], dt));
}

// A wall slot out of reach until the next list rebuild (wall_slot_listed says no): what
// wall_slot_force would find there, no contact and no history, set once instead of every step.
SILO_HD void drop_wall_slot(const ParticleView& p, int i, int k) {
    const int w = i * kWallSlots + k;
    p.wall_overlap[w] = 0.0;
    if (is_active_particle(p, i)) p.wall_history[w] = zero3();
}

// The rebuild rule: the lists are rebuilt before a step's contacts when some end has moved more
// than skin / 2 since the last build (the squared limit of displacement2).
SILO_HD double rebuild_limit2(double skin) { return 0.25 * skin * skin; }

// How far a point of a particle may be from where it was at a work-list build while the list is
// used: ends move at most skin / 2 from the lists' reference (rebuild_limit2), and a build that
// is not a rebuild (upload, overflow retry) finds them up to skin / 2 from it already. Twice that,
// for rounding: a wall slot is left out only if no step before the next build can touch.
SILO_HD double wall_list_margin(double skin) { return 2.0 * skin; }

// Whether the GPU's contact pass lists wall slot k of particle i at a list build (`margin`:
// wall_list_margin).
SILO_HD bool wall_slot_listed(const ParticleView& p, const RunParams* runs, int i, int k, double margin) {
    if (!is_active_particle(p, i)) return false;
    const RunParams& rp = runs[p.run[i]];
    return wall_slot_in_reach(rp.silo, body_of(p, rp, i), (p.status[i] & kExited) != 0, k, margin);
}

// All wall slots of particle i, in slot order (the CPU backend). Particles beyond every wall (most
// of a packing) skip the geometry: no contact and no history, as each slot would find.
SILO_HD void wall_forces(const ParticleView& p, const RunParams* runs, int i, double dt) {
    if (is_active_particle(p, i)) {
        const RunParams& rp = runs[p.run[i]];
        if (beyond_every_wall(rp.silo, body_of(p, rp, i))) {
            for (int k = 0; k < kWallSlots; ++k) drop_wall_slot(p, i, k);
            return;
        }
    }
    for (int k = 0; k < kWallSlots; ++k) wall_slot_force(p, runs, i, k, dt);
}

// Every contact whose result particle i owns: the slots of its half list and its walls.
SILO_HD void contact_forces(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                            int i, double dt) {
    for (int k = 0; k < nb.count[i]; ++k) pair_force_slot(p, nb, runs, i, k, dt);
    wall_forces(p, runs, i, dt);
}

// A force, a torque and the largest overlap they came with.
struct ForceSum {
    Vec3 F, T;
    double max_overlap;
};

SILO_HD ForceSum no_force() { return {zero3(), zero3(), 0.0}; }

// a + b, exactly b + a (IEEE addition and fmax commute): two GPU lanes that add each other's
// partial sums hold the same bits.
SILO_HD ForceSum add_sums(const ForceSum& a, const ForceSum& b) {
    return {a.F + b.F, a.T + b.T, fmax(a.max_overlap, b.max_overlap)};
}

// The order of the gather. Particle i's contacts are summed in kGatherLanes partial sums: lanes
// 0 and 1 take the entries of its half list whose partner j has j - i even (lane 0) or odd
// (lane 1), lanes 2 and 3 those of its reverse list whose owner o has i - o even or odd, each in
// list order (sorted by the other index); wall slot k goes to lane k mod kGatherLanes, after the
// lane's pairs. The partial sums are then added pairwise: (P0 + P1) + (P2 + P3). The GPU's
// particle pass runs the lanes on kGatherLanes threads and adds them with two shuffles (a
// particle's chain of dependent loads is then that of a few entries instead of all of them); the
// CPU runs them one after the other: the same sums in the same order, the same bits on both.
// A lane's share depends only on the touching pairs (open entries add nothing) and on index
// differences within the run: lists built at other times (a batch's rebuilds, a resume's) and a
// run's place in a batch give the same sums.
constexpr int kGatherLanes = 4;
// Entries of a list loaded before any of them is tested.
constexpr int kGatherAhead = 12;

// Adds lane `lane`'s entries of i's half list (kReverse false: i is body A, the slot's force acts
// on it) or reverse list (i is body B: minus the force), kGatherAhead at a time: their slots are
// loaded, then their overlaps, before any is tested (loads in flight together).
template <bool kReverse>
SILO_HD void add_lane_entries(const NeighborView& nb, int i, Vec3 x, int count, int parity, ForceSum& sum) {
    for (int k0 = 0; k0 < count; k0 += kGatherAhead) {
        int slot[kGatherAhead];
        double overlap[kGatherAhead];
        for (int u = 0; u < kGatherAhead; ++u) {
            const int row = slot_of(nb, i, k0 + u);
            slot[u] = -1;
            if (k0 + u < count) {
                const int s = kReverse ? nb.reverse_slot[row] : row;
                const int other = kReverse ? slot_owner(nb, s) : nb.partner[row];
                if (((i - other) & 1) == parity) slot[u] = s;
            }
        }
        for (int u = 0; u < kGatherAhead; ++u) overlap[u] = slot[u] >= 0 ? nb.pair_overlap[slot[u]] : 0.0;
        for (int u = 0; u < kGatherAhead; ++u) {
            if (overlap[u] == 0.0) continue;  // open (or not the lane's): no force, its other results are stale; NaN goes on
            const Vec3 force = kReverse ? -nb.pair_force[slot[u]] : nb.pair_force[slot[u]];
            sum.F += force;
            sum.T += torque_about(x, nb.pair_point[slot[u]], force);
            sum.max_overlap = fmax(sum.max_overlap, overlap[u]);
        }
    }
}

// Lane `lane`'s partial sum of particle i's contacts (centre x). Open wall slots (overlap 0) are
// skipped like open pair slots: adding their +0.0 would not change the sums' bits.
SILO_HD ForceSum gather_lane(const ParticleView& p, const NeighborView& nb, int i, Vec3 x, int lane) {
    ForceSum sum = no_force();
    if (lane < 2) {
        add_lane_entries<false>(nb, i, x, nb.count[i], lane, sum);
    } else {
        add_lane_entries<true>(nb, i, x, nb.reverse_count[i], lane - 2, sum);
    }
    for (int k = lane; k < kWallSlots; k += kGatherLanes) {
        const int w = i * kWallSlots + k;
        const double overlap = p.wall_overlap[w];
        if (overlap == 0.0) continue;  // NaN goes on: a blow-up must reach the force
        const Vec3 force = p.wall_force[w];
        sum.F += force;
        sum.T += torque_about(x, p.wall_point[w], force);
        sum.max_overlap = fmax(sum.max_overlap, overlap);
    }
    return sum;
}

// The partial sums of the lanes added in the gather's order.
static_assert(kGatherLanes == 4, "combine_lanes adds four partial sums");
SILO_HD ForceSum combine_lanes(const ForceSum* part) {
    return add_sums(add_sums(part[0], part[1]), add_sums(part[2], part[3]));
}

// The force on i of its contacts (centre x), lanes one after the other.
SILO_HD ForceSum gather_contacts(const ParticleView& p, const NeighborView& nb, int i, Vec3 x) {
    ForceSum part[kGatherLanes];
    for (int lane = 0; lane < kGatherLanes; ++lane) part[lane] = gather_lane(p, nb, i, x, lane);
    return combine_lanes(part);
}

// Gravity added to the contacts' sum: the total force on a particle of run rp.
SILO_HD ForceSum with_gravity(ForceSum f, const RunParams& rp) {
    f.F += rp.shape.mass * rp.gravity;
    return f;
}

// Total force and torque on i (centre x; its contacts in the gather's order, then gravity) and
// i's largest overlap.
SILO_HD ForceSum gather_forces(const ParticleView& p, const NeighborView& nb, const RunParams& rp, int i, Vec3 x) {
    return with_gravity(gather_contacts(p, nb, i, x), rp);
}

SILO_HD void store_forces(const ParticleView& p, int i, const ForceSum& f) {
    p.F[i] = f.F;
    p.T[i] = f.T;
    p.max_overlap[i] = f.max_overlap;
}

// Second half of the step: the forces, then the closing half kick (skipped when only evaluating
// forces at t = 0).
SILO_HD void finish_step(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                         int i, double dt, bool kick) {
    if (!is_active_particle(p, i)) {
        p.max_overlap[i] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    const ForceSum f = gather_forces(p, nb, rp, i, p.x[i]);
    store_forces(p, i, f);
    if (kick) {
        Vec3 v = p.v[i];
        Vec3 L = p.L[i];
        half_kick(v, L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * dt);
        p.v[i] = v;
        p.L[i] = L;
        p.omega[i] = angular_velocity(p.axis[i], L, inertia_of(rp));
    }
}

// finish_step (with the kick) of one step and begin_step of the next, for a pass that does both
// (the GPU's particle pass), from `contacts`, the gather of i's contacts (gather_contacts): the
// same arithmetic, the same final state. i's motion is loaded before anything of the step is
// stored: begin_step's loads would otherwise wait for finish_step's stores (the arrays might
// alias), one more round trip to memory in the step's longest chain. The angular velocity and
// momenta between the two halves are not stored: the second overwrites them.
SILO_HD void finish_and_begin_from(const ParticleView& p, const RunParams* runs, int i, double dt, std::int64_t next_step,
                                   const ForceSum& contacts) {
    if (!is_active_particle(p, i)) {
        p.max_overlap[i] = 0.0;
        p.displacement2[i] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    const ForceSum f = with_gravity(contacts, rp);
    Motion m = load_motion(p, i);
    store_forces(p, i, f);
    half_kick(m.v, m.L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * dt);
    begin_motion(p, rp, i, m, f.F, f.T, dt, next_step);
}

// The same with the gather in one thread (an inactive particle has no contacts to gather).
SILO_HD void finish_and_begin(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int i, double dt,
                              std::int64_t next_step) {
    const ForceSum contacts = is_active_particle(p, i) ? gather_contacts(p, nb, i, p.x[i]) : no_force();
    finish_and_begin_from(p, runs, i, dt, next_step, contacts);
}

}  // namespace silo
