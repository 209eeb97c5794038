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
SILO_HD BodyState body_of(const ParticleView& particles, const RunParams& params, int i) {
    return {particles.x[i],     particles.axis[i],      particles.v[i],
            particles.omega[i], params.shape.half_axis, params.shape.radius};
}

// What a step function knows of the particle's shape before reading its run (begin_motion).
enum class RunShape { kAny, kSpheres, kRods };

// What a step changes of one particle's motion, loaded together.
struct Motion {
    Vec3 x, v, L;
    Quat q;
    Vec3 axis;
};

SILO_HD Motion load_motion(const ParticleView& particles, int i) {
    return {particles.x[i], particles.v[i], particles.L[i], particles.q[i], particles.axis[i]};
}

// The first half of the step from i's `motion` and the forces F, T of the last evaluation: half
// kick, drift, exit detection, removal, displacement since the lists were built. Only particles
// that had exited before this step can be removed in it (one that falls from z >= 0 below
// -removal_depth in a single step is removed in the next).
//
// kShape: what the caller knows of i's run: kAny (the run's half axis decides), kSpheres (half axis
// 0) or kRods (half axis > 0), so that a caller with a copy of its step per shape compiles only
// that shape's drift. The same arithmetic either way.
template <RunShape kShape = RunShape::kAny>
SILO_HD_INLINE void begin_motion(const ParticleView& particles, const RunParams& params, int i, Motion motion, Vec3 F,
                                 Vec3 T, double dt, std::int64_t next_step) {
    const Inertia I = inertia_of(params);
    const bool exited_before = (particles.status[i] & kExited) != 0;
    // A particle that may be removed in this step keeps the forces it leaves with: no finish_step
    // stores any once it is inactive, and finish_and_begin none at all, so the final state is the
    // same however the steps are split into stretches. Stored here, not at the removal, so that F
    // and T need not stay live through the drift (registers).
    if (exited_before) {
        particles.F[i] = F;
        particles.T[i] = T;
    }
    Vec3 v = motion.v;
    Vec3 L = motion.L;
    half_kick(v, L, F, T, 1.0 / params.shape.mass, 0.5 * dt);
    Vec3 x = motion.x;
    const double z_before = x.z;
    // A sphere's orientation enters no force: it is not integrated (saves the rotation's
    // trigonometry on the hot path), and its q and axis keep their stored values; its angular
    // momentum still is integrated.
    Vec3 axis = motion.axis;
    if (kShape == RunShape::kAny ? params.shape.half_axis > 0.0 : kShape == RunShape::kRods) {
        Quat q = motion.q;
        drift(x, q, v, L, I, dt);
        axis = body_axis(q);
        particles.q[i] = q;
        particles.axis[i] = axis;
    } else {
        x += dt * v;
    }
    particles.x[i] = x;
    particles.v[i] = v;
    particles.L[i] = L;
    particles.omega[i] = angular_velocity(axis, L, I);

    const double ro = params.silo.orifice_radius;
    if (!exited_before && ro > 0.0 && z_before >= 0.0 && x.z < 0.0 && x.x * x.x + x.y * x.y < ro * ro) {
        particles.status[i] |= kExited;
        particles.exit_step[i] = next_step;
        particles.exit_velocity[i] = v;
    }
    if (exited_before && x.z < -params.removal_depth) {
        particles.status[i] = kExited;  // no longer active: dropped from every loop
        particles.displacement2[i] = 0.0;
        return;
    }
    if (kShape == RunShape::kSpheres) {
        // Both ends of a sphere are its centre plus or minus 0 times its (unit) axis: they and the
        // reference ends differ from the centres at most in the sign of a zero, which no squared
        // distance keeps, so the two distances are one, and the larger of them is it.
        particles.displacement2[i] = norm2(x - particles.ref_end0[i]);
        return;
    }
    Vec3 e0, e1;
    end_points(x, axis, params.shape.half_axis, e0, e1);
    particles.displacement2[i] = larger(norm2(e0 - particles.ref_end0[i]), norm2(e1 - particles.ref_end1[i]));
}

// First half of the step. `next_step` is the index of the step being completed (its end time is
// next_step * dt), recorded as the exit step of particles whose centre crosses z = 0 inside the
// orifice.
SILO_HD void begin_step(const ParticleView& particles, const RunParams* runs, int i, double dt,
                        std::int64_t next_step) {
    if (!is_active_particle(particles, i)) {
        particles.displacement2[i] = 0.0;
        return;
    }
    begin_motion(particles, runs[particles.run[i]], i, load_motion(particles, i), particles.F[i], particles.T[i], dt,
                 next_step);
}

// The results of slot `slot`. Most slots of a list with a skin are not touching (about 4 in 5
// in a packing of rods): their results are only the overlap 0, and the gather below reads
// nothing else of them. That halves the memory traffic of a step; the sums are the same bits
// (adding +0.0 to a sum that starts at +0.0 never changes it).
// The torques are the gather's (torque_about, with i's centre, which has not moved since the
// contact pass): the contact pass's chain is two cross products shorter.
SILO_HD void store_pair_outcome(const NeighborView& lists, int slot, const ContactOutcome& outcome) {
    lists.pair_overlap[slot] = outcome.overlap;
    if (outcome.overlap != 0.0) {  // touching, or NaN after a blow-up (it must reach the sums)
        lists.pair_force[slot] = outcome.force_on_a;
        lists.pair_point[slot] = outcome.point;
    }
}

// The contact of the pair (a < b) of run `run` (whose parameters both bodies take: partners always
// belong to it, the list build skips other runs) with its tangential history, updated in place.
// Every load of the contact is issued at once, none waiting on another: both statuses, both
// bodies, the run's parameters and the history. (Testing a's status before loading b's, and the
// run index before its parameters, made the GPU's contact pass a chain of five round trips to
// memory instead of two.) So a pair with an inactive particle is computed like any other and its
// outcome dropped: no contact, no history.
SILO_HD ContactOutcome pair_contact_update(const ParticleView& particles, const RunParams* runs, int a, int b, int run,
                                           Vec3& history, double dt) {
    const bool active = is_active_particle(particles, a) & is_active_particle(particles, b);
    const RunParams& params = runs[run];
    Vec3 h = history;
    ContactOutcome outcome =
        particle_contact(params.contact, body_of(particles, params, a), body_of(particles, params, b), h, dt);
    if (!active) {
        h = zero3();
        outcome = no_contact();
    }
    history = h;
    return outcome;
}

// Contact force of the pair (i, j) kept in slot `slot` of i's half list; `run` is i's run.
SILO_HD void pair_force(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, int i, int j,
                        int slot, int run, double dt) {
    store_pair_outcome(lists, slot, pair_contact_update(particles, runs, i, j, run, lists.history[slot], dt));
}

// Contact force of slot k of particle i's half list (k < count[i]).
SILO_HD void pair_force_slot(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, int i,
                             int k, double dt) {
    const int slot = slot_of(lists, i, k);
    pair_force(particles, lists, runs, i, lists.partner[slot], slot, particles.run[i], dt);
}

// The results of wall slot w = i * kWallSlots + k, stored like a pair slot's (store_pair_outcome).
SILO_HD void store_wall_outcome(const ParticleView& particles, int w, const ContactOutcome& outcome) {
    particles.wall_overlap[w] = outcome.overlap;
    if (outcome.overlap != 0.0) {
        particles.wall_force[w] = outcome.force_on_a;
        particles.wall_point[w] = outcome.point;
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
SILO_HD ContactOutcome wall_contact_update(const ParticleView& particles, const RunParams* runs, int i, int k, int run,
                                           double dt) {
    const int w = i * kWallSlots + k;
    const std::uint8_t status = particles.status[i];
    const RunParams& params = runs[run];
    Vec3 history = particles.wall_history[w];
    const ContactOutcome outcome =
        wall_slot_contact(params.contact, params.silo, body_of(particles, params, i), k, history, dt);
    if ((status & kActive) == 0) return no_contact();
    particles.wall_history[w] = history;
    return outcome;
}

SILO_HD_COLD void wall_slot_force(ParticleView particles, const RunParams* runs, int i, int k, int run, double dt) {
    store_wall_outcome(particles, i * kWallSlots + k, wall_contact_update(particles, runs, i, k, run, dt));
}

// A wall slot out of reach until the next list rebuild (wall_slot_listed says no): what
// wall_slot_force would find there, no contact and no history, set once instead of every step.
SILO_HD void drop_wall_slot(const ParticleView& particles, int i, int k) {
    const int w = i * kWallSlots + k;
    particles.wall_overlap[w] = 0.0;
    if (is_active_particle(particles, i)) particles.wall_history[w] = zero3();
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
SILO_HD bool wall_slot_listed(const ParticleView& particles, const RunParams* runs, int i, int k, double margin) {
    if (!is_active_particle(particles, i)) return false;
    const RunParams& params = runs[particles.run[i]];
    return wall_slot_in_reach(params.silo, body_of(particles, params, i), k, margin);
}

// All wall slots of particle i, in slot order (the shared kernels in plain loops: the reference
// the backends are checked against). Particles beyond every wall (most
// of a packing) skip the geometry: no contact and no history, as each slot would find. Inactive
// ones skip it too: no contact, histories kept (what wall_slot_force gives them).
SILO_HD void wall_forces(const ParticleView& particles, const RunParams* runs, int i, double dt) {
    if (!is_active_particle(particles, i)) {
        for (int k = 0; k < kWallSlots; ++k) particles.wall_overlap[i * kWallSlots + k] = 0.0;
        return;
    }
    const RunParams& params = runs[particles.run[i]];
    if (beyond_every_wall(params.silo, body_of(particles, params, i))) {
        for (int k = 0; k < kWallSlots; ++k) drop_wall_slot(particles, i, k);
        return;
    }
    for (int k = 0; k < kWallSlots; ++k) wall_slot_force(particles, runs, i, k, particles.run[i], dt);
}

// Every contact whose result particle i owns: the slots of its half list and its walls.
SILO_HD void contact_forces(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, int i,
                            double dt) {
    for (int k = 0; k < lists.count[i]; ++k) pair_force_slot(particles, lists, runs, i, k, dt);
    wall_forces(particles, runs, i, dt);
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
SILO_HD GatherEntries load_entries(const NeighborView& lists, int i, int first_slot, int count) {
    GatherEntries entries;
    for (int u = 0; u < kGatherAhead; ++u) {
        const int row = slot_of(lists, i, first_slot + u);
        entries.slot[u] = first_slot + u >= count ? -1 : (kReverse ? lists.reverse_slot[row] : row);
    }
    for (int u = 0; u < kGatherAhead; ++u)
        entries.overlap[u] = entries.slot[u] >= 0 ? lists.pair_overlap[entries.slot[u]] : 0.0;
    return entries;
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
SILO_HD void add_entry(Vec3 x, const EntryResult& entry, Vec3& F, Vec3& T, double& max_ov) {
    if (entry.overlap == 0.0) return;  // adds nothing
    F += entry.force_on_i;
    T += torque_about(x, entry.point, entry.force_on_i);
    max_ov = larger(max_ov, entry.overlap);
}

// Adds loaded entries in list order to the force and torque on i (centre x): the slot's force for
// the half list (i is body A), minus it for the reverse list (i is body B). The forces and points
// of kGatherBatch entries are loaded (where touching) before any of them is added: all their
// loads in flight together, not one round trip to memory per touching entry.
constexpr int kGatherBatch = 2;

template <bool kReverse>
SILO_HD void add_entries(const NeighborView& lists, Vec3 x, const GatherEntries& entries, Vec3& F, Vec3& T,
                         double& max_ov) {
    for (int u0 = 0; u0 < kGatherAhead; u0 += kGatherBatch) {
        Vec3 force[kGatherBatch], point[kGatherBatch];
        for (int u = 0; u < kGatherBatch; ++u) {
            const bool touching =
                entries.overlap[u0 + u] != 0.0;  // open (or past the end): its results are stale; NaN goes on
            force[u] = touching ? lists.pair_force[entries.slot[u0 + u]] : zero3();
            point[u] = touching ? lists.pair_point[entries.slot[u0 + u]] : x;
        }
        for (int u = 0; u < kGatherBatch; ++u)
            add_entry(x, {kReverse ? -force[u] : force[u], point[u], entries.overlap[u0 + u]}, F, T, max_ov);
    }
}

// The rest of a list after its first kGatherAhead entries.
template <bool kReverse>
SILO_HD void gather_tail(const NeighborView& lists, int i, Vec3 x, int count, Vec3& F, Vec3& T, double& max_ov) {
    for (int k0 = kGatherAhead; k0 < count; k0 += kGatherAhead)
        add_entries<kReverse>(lists, x, load_entries<kReverse>(lists, i, k0, count), F, T, max_ov);
}

// Adds the results of particle i's slots in list order: all of its reverse list (owners
// ascending), then all of its half list (partners ascending). The first entries of both lists are
// loaded together up front; the sums are the same, in the same order, on both backends. Reverse
// entries first is the order in which a pass over the particles in ascending order meets them:
// the CPU adds each pair's reaction to its partner's sum as the owner computes it
// (engine/cpu/cpu_step.hpp), with no stored result to gather.
SILO_HD void gather_slots(const NeighborView& lists, int i, Vec3 x, Vec3& F, Vec3& T, double& max_ov) {
    const int count = lists.count[i];
    const int reverse_count = lists.reverse_count[i];
    const GatherEntries half = load_entries<false>(lists, i, 0, count);
    const GatherEntries reverse = load_entries<true>(lists, i, 0, reverse_count);
    add_entries<true>(lists, x, reverse, F, T, max_ov);
    gather_tail<true>(lists, i, x, reverse_count, F, T, max_ov);
    add_entries<false>(lists, x, half, F, T, max_ov);
    gather_tail<false>(lists, i, x, count, F, T, max_ov);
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
SILO_HD ForceSum gather_walls(const ParticleView& particles, int i, Vec3 x) {
    double overlap[kWallSlots];
    for (int k = 0; k < kWallSlots; ++k) overlap[k] = particles.wall_overlap[i * kWallSlots + k];
    ForceSum sum{zero3(), zero3(), 0.0};
    for (int k = 0; k < kWallSlots; ++k) {
        if (overlap[k] == 0.0) continue;
        add_wall_result(x, particles.wall_force[i * kWallSlots + k], particles.wall_point[i * kWallSlots + k],
                        overlap[k], sum);
    }
    return sum;
}

// Total force and torque on i: its pair contacts (summed in list order, gather_slots: F, T,
// largest overlap max_ov), then its walls, then gravity; and i's largest overlap.
SILO_HD ForceSum total_force(const RunParams& params, Vec3 F, Vec3 T, double max_ov, const ForceSum& walls) {
    ForceSum forces{F, T, 0.0};
    forces.F += walls.F;
    forces.T += walls.T;
    forces.F += params.shape.mass * params.gravity;
    forces.max_overlap = larger(max_ov, walls.max_overlap);
    return forces;
}

// Total force and torque on i (centre x; pairs in gather_slots' order, then walls, then gravity) and i's
// largest overlap, from the results the contact pass stored.
SILO_HD ForceSum gather_forces(const ParticleView& particles, const NeighborView& lists, const RunParams& params, int i,
                               Vec3 x) {
    Vec3 F = zero3(), T = zero3();
    double max_ov = 0.0;
    gather_slots(lists, i, x, F, T, max_ov);
    return total_force(params, F, T, max_ov, gather_walls(particles, i, x));
}

SILO_HD void store_forces(const ParticleView& particles, int i, const ForceSum& forces) {
    particles.F[i] = forces.F;
    particles.T[i] = forces.T;
    particles.max_overlap[i] = forces.max_overlap;
}

// The closing half kick of one step with i's total `forces`, and begin_motion of the next, the
// `motion` (loaded before anything of the step was stored) kept in registers between them: the
// same arithmetic and the same final state as finish_step then begin_step, once the last step of
// a stretch is a finish_step. Not stored, because begin_motion overwrites them or nothing reads
// them before the next finish_step: the angular velocity and momenta between the two halves, and
// the forces and torques (read only by the begin_step that starts a stretch of steps and by
// checkpoints, both after a finish_step; a removed particle's are kept by begin_motion).
// kShape as for begin_motion.
template <RunShape kShape = RunShape::kAny>
SILO_HD_INLINE void kick_and_begin(const ParticleView& particles, const RunParams& params, int i,
                                   const ForceSum& forces, Motion motion, double dt, std::int64_t next_step) {
    particles.max_overlap[i] = forces.max_overlap;
    half_kick(motion.v, motion.L, forces.F, forces.T, 1.0 / params.shape.mass, 0.5 * dt);
    begin_motion<kShape>(particles, params, i, motion, forces.F, forces.T, dt, next_step);
}

// The end of the step for i with its total `forces`: the forces stored, then the closing half kick
// (skipped when only evaluating forces at t = 0).
SILO_HD void store_and_kick(const ParticleView& particles, const RunParams& params, int i, const ForceSum& forces,
                            double dt, bool kick) {
    store_forces(particles, i, forces);
    if (kick) {
        Vec3 v = particles.v[i];
        Vec3 L = particles.L[i];
        half_kick(v, L, forces.F, forces.T, 1.0 / params.shape.mass, 0.5 * dt);
        particles.v[i] = v;
        particles.L[i] = L;
        particles.omega[i] = angular_velocity(particles.axis[i], L, inertia_of(params));
    }
}

// Second half of the step: the forces, then the closing half kick (store_and_kick).
SILO_HD void finish_step(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, int i,
                         double dt, bool kick) {
    if (!is_active_particle(particles, i)) {
        particles.max_overlap[i] = 0.0;
        return;
    }
    const RunParams& params = runs[particles.run[i]];
    store_and_kick(particles, params, i, gather_forces(particles, lists, params, i, particles.x[i]), dt, kick);
}

}  // namespace silo
