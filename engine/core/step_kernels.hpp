// The per-particle bodies of one time step, shared verbatim by the CPU backend (OpenMP loops)
// and the CUDA backend (one thread per particle). A backend only decides how to loop over i.
//
// Order of one step (t -> t + dt):
//   begin_step     half kick with the old forces, drift, exit detection, displacement check
//   [rebuild the neighbour lists if some end moved more than skin / 2]
//   contact_forces every slot of i's half list and i's walls: contact law, history update
//   finish_step    gather those results in fixed order (gather_slots), gravity, second half kick
#pragma once

#include "engine/core/run_params.hpp"
#include "engine/core/state_view.hpp"
#include "engine/physics/particle_contact.hpp"
#include "engine/physics/walls.hpp"

namespace silo {

// The body the contact laws see, read from the arrays where it is needed (a packed copy written by
// each begin_step made the GPU's particle pass slower and its contact pass no faster).
SILO_HD BodyState body_of(const ParticleView& p, const RunParams& rp, int i) {
    return {p.x[i], p.axis[i], p.v[i], p.omega[i], rp.shape.half_axis, rp.shape.radius};
}

// What a step function knows of the particle's shape before reading its run (begin_motion).
enum class RunShape { kAny, kSpheres, kRods };

// What a step changes of one particle's motion, loaded together.
struct Motion {
    Vec3 x, v, L;
    Quat q;
    Vec3 axis;
};

SILO_HD Motion load_motion(const ParticleView& p, int i) { return {p.x[i], p.v[i], p.L[i], p.q[i], p.axis[i]}; }

// The first half of the step from i's motion m and the forces F, T of the last evaluation: half
// kick, drift, exit detection, removal, displacement since the lists were built. Only particles
// that had exited before this step can be removed in it (one that falls from z >= 0 below
// -removal_depth in a single step is removed in the next).
//
// kShape: what the caller knows of i's run: kAny (the run's half axis decides), kSpheres (half axis
// 0) or kRods (half axis > 0), so that a caller with a copy of its step per shape compiles only
// that shape's drift. The same arithmetic either way.
template <RunShape kShape = RunShape::kAny>
SILO_HD_INLINE void begin_motion(const ParticleView& p, const RunParams& rp, int i, Motion m, Vec3 F, Vec3 T,
                                 double dt, std::int64_t next_step) {
    const Inertia I = inertia_of(rp);
    const bool exited_before = (p.status[i] & kExited) != 0;
    // A particle that may be removed in this step keeps the forces it leaves with: no finish_step
    // stores any once it is inactive, and finish_and_begin none at all, so the final state is the
    // same however the steps are split into stretches. Stored here, not at the removal, so that F
    // and T need not stay live through the drift (registers).
    if (exited_before) {
        p.F[i] = F;
        p.T[i] = T;
    }
    Vec3 v = m.v;
    Vec3 L = m.L;
    half_kick(v, L, F, T, 1.0 / rp.shape.mass, 0.5 * dt);
    Vec3 x = m.x;
    const double z_before = x.z;
    // A sphere's orientation enters no force: it is not integrated (saves the rotation's
    // trigonometry on the hot path), and its q and axis keep their stored values; its angular
    // momentum still is integrated.
    Vec3 axis = m.axis;
    if (kShape == RunShape::kAny ? rp.shape.half_axis > 0.0 : kShape == RunShape::kRods) {
        Quat q = m.q;
        drift(x, q, v, L, I, dt);
        axis = body_axis(q);
        p.q[i] = q;
        p.axis[i] = axis;
    } else {
        x += dt * v;
    }
    p.x[i] = x;
    p.v[i] = v;
    p.L[i] = L;
    p.omega[i] = angular_velocity(axis, L, I);

    const double ro = rp.silo.orifice_radius;
    if (!exited_before && ro > 0.0 && z_before >= 0.0 && x.z < 0.0 && x.x * x.x + x.y * x.y < ro * ro) {
        p.status[i] |= kExited;
        p.exit_step[i] = next_step;
        p.exit_velocity[i] = v;
    }
    if (exited_before && x.z < -rp.removal_depth) {
        p.status[i] = kExited;  // no longer active: dropped from every loop
        p.displacement2[i] = 0.0;
        return;
    }
    if (kShape == RunShape::kSpheres) {
        // Both ends of a sphere are its centre plus or minus 0 times its (unit) axis: they and the
        // reference ends differ from the centres at most in the sign of a zero, which no squared
        // distance keeps, so the two distances are one, and the larger of them is it.
        p.displacement2[i] = norm2(x - p.ref_end0[i]);
        return;
    }
    Vec3 e0, e1;
    end_points(x, axis, rp.shape.half_axis, e0, e1);
    p.displacement2[i] = larger(norm2(e0 - p.ref_end0[i]), norm2(e1 - p.ref_end1[i]));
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

// The contact of the pair (a < b) of run `run` (whose parameters both bodies take: partners always
// belong to it, the list build skips other runs) with its tangential history, updated in place.
// Every load of the contact is issued at once, none waiting on another: both statuses, both
// bodies, the run's parameters and the history. (Testing a's status before loading b's, and the
// run index before its parameters, made the GPU's contact pass a chain of five round trips to
// memory instead of two.) So a pair with an inactive particle is computed like any other and its
// outcome dropped: no contact, no history.
SILO_HD ContactOutcome pair_contact_update(const ParticleView& p, const RunParams* runs, int a, int b, int run,
                                           Vec3& history, double dt) {
    const bool active = is_active_particle(p, a) & is_active_particle(p, b);
    const RunParams& rp = runs[run];
    Vec3 h = history;
    ContactOutcome o = particle_contact(rp.contact, body_of(p, rp, a), body_of(p, rp, b), h, dt);
    if (!active) {
        h = zero3();
        o = no_contact();
    }
    history = h;
    return o;
}

// Contact force of the pair (i, j) kept in slot `slot` of i's half list; `run` is i's run.
SILO_HD void pair_force(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int i, int j,
                        int slot, int run, double dt) {
    store_pair_outcome(nb, slot, pair_contact_update(p, runs, i, j, run, nb.history[slot], dt));
}

// Contact force of slot k of particle i's half list (k < count[i]).
SILO_HD void pair_force_slot(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                             int i, int k, double dt) {
    const int slot = slot_of(nb, i, k);
    pair_force(p, nb, runs, i, nb.partner[slot], slot, p.run[i], dt);
}

// The results of wall slot w = i * kWallSlots + k, stored like a pair slot's (store_pair_outcome).
SILO_HD void store_wall_outcome(const ParticleView& p, int w, const ContactOutcome& o) {
    p.wall_overlap[w] = o.overlap;
    if (o.overlap != 0.0) {
        p.wall_force[w] = o.force_on_a;
        p.wall_point[w] = o.point;
    }
}

// Wall slot k (WallSlot) of particle i, of run `run`. Walls need only the positions after
// begin_step, like the pairs, so they belong to the contact pass: a GPU runs each slot as an entry
// of its own, in parallel with the pair slots (five in series were the longest chain of the pass).
// An inactive particle's slots hold no contact; their histories are kept. Like pair_force, every
// load is issued at once (status, run parameters, body, history) and the outcome of an inactive
// particle dropped. A call on the GPU (SILO_HD_COLD): inlined, the wall geometry's registers
// count against the pair contact's in the same kernel. The view comes by value: a reference to
// the kernel's parameter made nvcc copy the whole view to local memory, and every array address
// of the contact pass was then a load from there.
SILO_HD ContactOutcome wall_contact_update(const ParticleView& p, const RunParams* runs, int i, int k, int run,
                                           double dt) {
    const int w = i * kWallSlots + k;
    const std::uint8_t status = p.status[i];
    const RunParams& rp = runs[run];
    Vec3 history = p.wall_history[w];
    const ContactOutcome o =
        wall_slot_contact(rp.contact, rp.silo, body_of(p, rp, i), k, history, dt);
    if ((status & kActive) == 0) return no_contact();
    p.wall_history[w] = history;
    return o;
}

SILO_HD_COLD void wall_slot_force(ParticleView p, const RunParams* runs, int i, int k, int run, double dt) {
    store_wall_outcome(p, i * kWallSlots + k, wall_contact_update(p, runs, i, k, run, dt));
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

// Both backends list, at each neighbour-list build, the wall slots a particle can touch before the
// next build, and compute only those. How far a point of a particle may be from where it was at
// a listing while the list is used: ends move at most skin / 2 from the lists' reference (rebuild_limit2), and a build that
// is not a rebuild (upload, overflow retry) finds them up to skin / 2 from it already. Twice that,
// for rounding: a wall slot is left out only if no step before the next build can touch.
SILO_HD double wall_list_margin(double skin) { return 2.0 * skin; }

// Whether wall slot k of particle i is listed at a list build (`margin`: wall_list_margin).
SILO_HD bool wall_slot_listed(const ParticleView& p, const RunParams* runs, int i, int k, double margin) {
    if (!is_active_particle(p, i)) return false;
    const RunParams& rp = runs[p.run[i]];
    return wall_slot_in_reach(rp.silo, body_of(p, rp, i), k, margin);
}

// All wall slots of particle i, in slot order (the shared kernels in plain loops: the reference
// the backends are checked against). Particles beyond every wall (most
// of a packing) skip the geometry: no contact and no history, as each slot would find. Inactive
// ones skip it too: no contact, histories kept (what wall_slot_force gives them).
SILO_HD void wall_forces(const ParticleView& p, const RunParams* runs, int i, double dt) {
    if (!is_active_particle(p, i)) {
        for (int k = 0; k < kWallSlots; ++k) p.wall_overlap[i * kWallSlots + k] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    if (beyond_every_wall(rp.silo, body_of(p, rp, i))) {
        for (int k = 0; k < kWallSlots; ++k) drop_wall_slot(p, i, k);
        return;
    }
    for (int k = 0; k < kWallSlots; ++k) wall_slot_force(p, runs, i, k, p.run[i], dt);
}

// Every contact whose result particle i owns: the slots of its half list and its walls.
SILO_HD void contact_forces(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                            int i, double dt) {
    for (int k = 0; k < nb.count[i]; ++k) pair_force_slot(p, nb, runs, i, k, dt);
    wall_forces(p, runs, i, dt);
}

// The gather below: kGatherAhead entries of a list whose slot indices and overlaps are loaded
// before any of them is tested, so that their loads are in flight together instead of one
// dependent chain per entry (the GPU's particle pass waits on memory).
constexpr int kGatherAhead = 8;

struct GatherEntries {
    int slot[kGatherAhead];
    double overlap[kGatherAhead];
};

// Entries k0 .. k0 + kGatherAhead of particle i's half list (kReverse false) or reverse list.
template <bool kReverse>
SILO_HD GatherEntries load_entries(const NeighborView& nb, int i, int k0, int count) {
    GatherEntries e;
    for (int u = 0; u < kGatherAhead; ++u) {
        const int row = slot_of(nb, i, k0 + u);
        e.slot[u] = k0 + u >= count ? -1 : (kReverse ? nb.reverse_slot[row] : row);
    }
    for (int u = 0; u < kGatherAhead; ++u) e.overlap[u] = e.slot[u] >= 0 ? nb.pair_overlap[e.slot[u]] : 0.0;
    return e;
}

// One pair contact's result as particle i sees it: the force on i (the slot's force where i is
// body A, minus it where i is body B: adding the negation gives the bits of subtracting), the
// contact point and the overlap.
struct EntryResult {
    Vec3 force_on_i, point;
    double overlap;
};

// Adds an entry's result to the force and torque on i (centre x) and to its largest overlap. Only
// touching results (overlap != 0, NaN included: a blow-up must reach the sums) are added.
SILO_HD void add_entry(Vec3 x, const EntryResult& e, Vec3& F, Vec3& T, double& max_ov) {
    if (e.overlap == 0.0) return;  // adds nothing
    F += e.force_on_i;
    T += torque_about(x, e.point, e.force_on_i);
    max_ov = larger(max_ov, e.overlap);
}

// Adds loaded entries in list order to the force and torque on i (centre x): the slot's force for
// the half list (i is body A), minus it for the reverse list (i is body B). The forces and points
// of kGatherBatch entries are loaded (where touching) before any of them is added: all their
// loads in flight together, not one round trip to memory per touching entry.
constexpr int kGatherBatch = 2;

template <bool kReverse>
SILO_HD void add_entries(const NeighborView& nb, Vec3 x, const GatherEntries& e, Vec3& F, Vec3& T, double& max_ov) {
    for (int u0 = 0; u0 < kGatherAhead; u0 += kGatherBatch) {
        Vec3 force[kGatherBatch], point[kGatherBatch];
        for (int u = 0; u < kGatherBatch; ++u) {
            const bool touching = e.overlap[u0 + u] != 0.0;  // open (or past the end): its results are stale; NaN goes on
            force[u] = touching ? nb.pair_force[e.slot[u0 + u]] : zero3();
            point[u] = touching ? nb.pair_point[e.slot[u0 + u]] : x;
        }
        for (int u = 0; u < kGatherBatch; ++u)
            add_entry(x, {kReverse ? -force[u] : force[u], point[u], e.overlap[u0 + u]}, F, T, max_ov);
    }
}

// The rest of a list after its first kGatherAhead entries.
template <bool kReverse>
SILO_HD void gather_tail(const NeighborView& nb, int i, Vec3 x, int count, Vec3& F, Vec3& T, double& max_ov) {
    for (int k0 = kGatherAhead; k0 < count; k0 += kGatherAhead)
        add_entries<kReverse>(nb, x, load_entries<kReverse>(nb, i, k0, count), F, T, max_ov);
}

// Adds the results of particle i's slots in list order: all of its reverse list (owners
// ascending), then all of its half list (partners ascending). The first entries of both lists are
// loaded together up front; the sums are the same, in the same order, on both backends. Reverse
// entries first is the order in which a pass over the particles in ascending order meets them:
// the CPU adds each pair's reaction to its partner's sum as the owner computes it
// (engine/cpu/cpu_step.hpp), with no stored result to gather.
SILO_HD void gather_slots(const NeighborView& nb, int i, Vec3 x, Vec3& F, Vec3& T, double& max_ov) {
    const int count = nb.count[i];
    const int reverse_count = nb.reverse_count[i];
    const GatherEntries half = load_entries<false>(nb, i, 0, count);
    const GatherEntries reverse = load_entries<true>(nb, i, 0, reverse_count);
    add_entries<true>(nb, x, reverse, F, T, max_ov);
    gather_tail<true>(nb, i, x, reverse_count, F, T, max_ov);
    add_entries<false>(nb, x, half, F, T, max_ov);
    gather_tail<false>(nb, i, x, count, F, T, max_ov);
}

// A force, a torque and the largest overlap they came with.
struct ForceSum {
    Vec3 F, T;
    double max_overlap;
};

// Adds one wall contact's result to the sum of i's wall contacts (centre x): as a pair entry is
// added (add_entry: open slots skipped, NaN goes on).
SILO_HD void add_wall_result(Vec3 x, Vec3 force, Vec3 point, double overlap, ForceSum& sum) {
    add_entry(x, {force, point, overlap}, sum.F, sum.T, sum.max_overlap);
}

// The sum of particle i's wall contacts (centre x), slot by slot from zero.
SILO_HD ForceSum gather_walls(const ParticleView& p, int i, Vec3 x) {
    double overlap[kWallSlots];
    for (int k = 0; k < kWallSlots; ++k) overlap[k] = p.wall_overlap[i * kWallSlots + k];
    ForceSum sum{zero3(), zero3(), 0.0};
    for (int k = 0; k < kWallSlots; ++k) {
        if (overlap[k] == 0.0) continue;
        add_wall_result(x, p.wall_force[i * kWallSlots + k], p.wall_point[i * kWallSlots + k], overlap[k], sum);
    }
    return sum;
}

// Total force and torque on i: its pair contacts (summed in list order, gather_slots: F, T,
// largest overlap max_ov), then its walls, then gravity; and i's largest overlap.
SILO_HD ForceSum total_force(const RunParams& rp, Vec3 F, Vec3 T, double max_ov, const ForceSum& walls) {
    ForceSum f{F, T, 0.0};
    f.F += walls.F;
    f.T += walls.T;
    f.F += rp.shape.mass * rp.gravity;
    f.max_overlap = larger(max_ov, walls.max_overlap);
    return f;
}

// Total force and torque on i (centre x; pairs in gather_slots' order, then walls, then gravity) and i's
// largest overlap, from the results the contact pass stored.
SILO_HD ForceSum gather_forces(const ParticleView& p, const NeighborView& nb, const RunParams& rp, int i, Vec3 x) {
    Vec3 F = zero3(), T = zero3();
    double max_ov = 0.0;
    gather_slots(nb, i, x, F, T, max_ov);
    return total_force(rp, F, T, max_ov, gather_walls(p, i, x));
}

SILO_HD void store_forces(const ParticleView& p, int i, const ForceSum& f) {
    p.F[i] = f.F;
    p.T[i] = f.T;
    p.max_overlap[i] = f.max_overlap;
}

// The closing half kick of one step with i's total force f, and begin_motion of the next, the
// motion m (loaded before anything of the step was stored) kept in registers between them: the
// same arithmetic and the same final state as finish_step then begin_step, once the last step of
// a stretch is a finish_step. Not stored, because begin_motion overwrites them or nothing reads
// them before the next finish_step: the angular velocity and momenta between the two halves, and
// the forces and torques (read only by the begin_step that starts a stretch of steps and by
// checkpoints, both after a finish_step; a removed particle's are kept by begin_motion).
// kShape as for begin_motion.
template <RunShape kShape = RunShape::kAny>
SILO_HD_INLINE void kick_and_begin(const ParticleView& p, const RunParams& rp, int i, const ForceSum& f, Motion m,
                                   double dt, std::int64_t next_step) {
    p.max_overlap[i] = f.max_overlap;
    half_kick(m.v, m.L, f.F, f.T, 1.0 / rp.shape.mass, 0.5 * dt);
    begin_motion<kShape>(p, rp, i, m, f.F, f.T, dt, next_step);
}

// The end of the step for i with its total force f: the forces stored, then the closing half kick
// (skipped when only evaluating forces at t = 0).
SILO_HD void store_and_kick(const ParticleView& p, const RunParams& rp, int i, const ForceSum& f, double dt,
                            bool kick) {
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

// Second half of the step: the forces, then the closing half kick (store_and_kick).
SILO_HD void finish_step(const ParticleView& p, const NeighborView& nb, const RunParams* runs,
                         int i, double dt, bool kick) {
    if (!is_active_particle(p, i)) {
        p.max_overlap[i] = 0.0;
        return;
    }
    const RunParams& rp = runs[p.run[i]];
    store_and_kick(p, rp, i, gather_forces(p, nb, rp, i, p.x[i]), dt, kick);
}

}  // namespace silo
