// One time step of the CPU backend, particle by particle, in a single pass over the particles
// where the shared kernels' loop order (engine/core/step_kernels.hpp: a contact pass over all
// particles, then a gather pass) would take two. The arithmetic is that of the shared functions,
// called in the same order on the same values, so the bits are those of step_kernels.hpp (and of
// the GPU). The gather's order (gather_slots: reverse entries by ascending owner, then the half
// list by ascending partner) is the order in which an ascending pass meets the contacts:
//   - when owner k computes its slot with partner j > k, it adds the reaction to j's ContactSum at
//     once; j's sum thus receives its reverse entries in owner order, and nothing is stored for a
//     gather;
//   - when particle i is reached, every owner k < i has added its share, so i's sum holds all its
//     reverse entries; i's own slots are added to it in slot order as they are computed;
//   - no later particle reads i's body in this step (a particle reads only partners above it), so
//     i's step can be finished and the next one begun at once.
// With several threads each takes a contiguous chunk of particles (engine/cpu/step_schedule.hpp).
// A slot whose partner lies beyond the owner's chunk (a "cross slot") is computed by both chunks,
// as LAMMPS computes a pair across two domains on both ranks (newton off): by the partner's chunk
// before any of its particles, for the reaction on its particle (whose other owners all lie in the
// chunk, above the cross slot's owner), and by the owner's chunk in its pass, for the owner's sum.
// The two computations have the same inputs (bodies of the step's start, the same history: the
// partner's chunk keeps its own copy, updated as the owner updates the slot's) and give the same
// bits, so nothing computed crosses between the threads; only the bodies do, copied in bulk once a
// step (engine/cpu/boundary_bodies.hpp): a chunk reads another chunk's bodies only from its own
// copies (FusedStep::ghosts). Each step reads the packed bodies from one buffer and writes them to
// the other (FusedStep::bodies, next_bodies), so that the copies are taken from bodies no chunk is
// rewriting.
#pragma once

#include <cstdint>

#include "engine/core/cpu_vectors.hpp"
#include "engine/core/step_kernels.hpp"

namespace silo {

// A pair slot's result: the force on the lower-index particle, the contact point and the overlap,
// together in one place (one or two cache lines, not three).
struct PairResult {
    Vec3 force, point;
    double overlap;
};

// Stored whole, touching or not (no_contact: zero force at the origin).
inline void store_pair_result(PairResult& result, const ContactOutcome& outcome) {
    result = {outcome.force_on_a, outcome.point, outcome.overlap};
}

// The pair contacts of a particle added so far: force, torque and largest overlap, the three sums
// gather_slots forms, in its order. Zero between steps: the particle's step takes it and clears it.
struct alignas(64) ContactSum {
    Vec3 F, T;
    double max_overlap;
};

// Adds a contact's result to a sum (centre x), as gather_slots' add_entry does.
SILO_HD_INLINE void add_to_sum(ContactSum& sum, Vec3 x, Vec3 force, Vec3 point, double overlap) {
    sum.F += force;
    sum.T += torque_about(x, point, force);
    sum.max_overlap = larger(sum.max_overlap, overlap);
}

// A copy of the body the contact laws see (body_of) and of whether the particle is active, packed
// in two cache lines: a partner's body is then two lines from memory, not one line from each of
// four arrays. Written whenever begin_step moves the particle.
struct alignas(64) PackedBody {
    BodyState body;
    int active;  // is_active_particle at the step's start
};

inline void pack_body(const ParticleView& particles, const RunParams* runs, PackedBody* bodies, int i) {
    bodies[i].body = body_of(particles, runs[particles.run[i]], i);
    bodies[i].active = is_active_particle(particles, i);
}

// pack_body after a sphere's step, into a buffer that holds the sphere's body of an earlier step:
// of its body only the centre, velocity and angular velocity change (its axis is never turned, its
// radius and half axis are its run's), and its activity.
inline void pack_sphere_motion(const ParticleView& particles, PackedBody* bodies, int i) {
    BodyState& b = bodies[i].body;
    b.x = particles.x[i];
    b.v = particles.v[i];
    b.omega = particles.omega[i];
    bodies[i].active = is_active_particle(particles, i);
}

// The wall slots of particle i that the schedule lists (bit k of `listed`: wall_slot_in_reach at
// the last listing); the others hold no contact until the next listing. `drop_unlisted` on the
// first evaluation after a listing sets those to no contact (drop_wall_slot), as every evaluation
// of wall_forces would find them; later evaluations leave them as they are.
inline void cpu_wall_slots(const ParticleView& particles, const RunParams* runs, int i, unsigned listed,
                           bool drop_unlisted, double dt) {
    for (int k = 0; k < kWallSlots; ++k) {
        if (listed & (1u << k)) {
            wall_slot_force(particles, runs, i, k, particles.run[i], dt);
        } else if (drop_unlisted) {
            drop_wall_slot(particles, i, k);
        }
    }
}

// The shape all of a state's runs have (RunShape::kAny where they differ): with one shape only (a
// single run, or a batch of one shape), the step of each particle is chosen without looking at its
// run.
inline RunShape shape_of_runs(const RunParams* runs, int run_count) {
    int spheres = 0;
    for (int r = 0; r < run_count; ++r) spheres += runs[r].shape.half_axis == 0.0;
    return spheres == run_count ? RunShape::kSpheres : spheres == 0 ? RunShape::kRods : RunShape::kAny;
}

// What the fused pass of one particle needs besides the views.
struct FusedStep {
    const RunParams* runs;
    RunShape run_shape;  // of every run (shape_of_runs)
    CpuVectors vectors;  // which instructions the sphere blocks use
    const PackedBody* bodies;  // at the step's start: what every contact of the step reads
    PackedBody* next_bodies;   // written as each particle begins the next step
    ContactSum* sums;          // per particle, zero between steps
    PairResult* results;       // per pair slot (i * capacity + k), when `record`
    bool record;               // store every slot's result (for contacts() and the diagnostics)
    const unsigned* wall_listed;
    bool drop_unlisted;
    double dt;
    bool kick;                 // false: only evaluate the forces (t = 0)
    bool begin_next;           // begin the next step (index next_step) after finishing this one (needs kick)
    std::int64_t next_step;
    // With several chunks, the pass's chunk's copies of the bodies it reads from other chunks
    // (engine/cpu/boundary_bodies.hpp) and, by particle, where each lies among them.
    const PackedBody* ghosts = nullptr;
    const int* ghost_of = nullptr;
};

// The body at the step's start of particle k of another chunk than the pass's: the chunk's copy.
SILO_HD_INLINE const PackedBody& other_chunk_body(const FusedStep& step, int k) {
    return step.ghosts[step.ghost_of[k]];
}

// pair_contact_update of the pair (a, b) (a the owner, of run `run`) with the packed bodies and
// their activity at the step's start: the same contact of the same values (partners share the
// owner's run, so a partner's own body_of is the one pair_contact_update forms), whichever chunk
// computes it.
inline ContactOutcome cross_pair_contact(const FusedStep& step, const PackedBody& a, const PackedBody& b, int run,
                                         Vec3& history) {
    const bool active = a.active & b.active;
    Vec3 h = history;
    ContactOutcome outcome = particle_contact(step.runs[run].contact, a.body, b.body, h, step.dt);
    if (!active) {
        h = zero3();
        outcome = no_contact();
    }
    history = h;
    return outcome;
}

// A touching pair's `outcome` (slot `slot`, owner body a, partner j with body b): added to the
// owner's sum and, as the reaction, to the partner's; stored when the step records.
inline void add_pair(const FusedStep& step, int slot, int j, const BodyState& a, const BodyState& b,
                     const ContactOutcome& outcome, ContactSum& mine) {
    add_to_sum(mine, a.x, outcome.force_on_a, outcome.point, outcome.overlap);
    add_to_sum(step.sums[j], b.x, -outcome.force_on_a, outcome.point, outcome.overlap);
    if (step.record) store_pair_result(step.results[slot], outcome);
}

// How many of particle i's slots (from `base`, `count` of them) are its own in a chunk ending at
// chunk_end: partners ascend, so the cross slots (partner at or beyond chunk_end) are the last ones.
SILO_HD_INLINE int own_slot_count(const NeighborView& lists, int base, int count, int chunk_end) {
    int own = count;
    while (own > 0 && lists.partner[base + own - 1] >= chunk_end) --own;
    return own;
}

// Particle i's own pair slots (partner below chunk_end; the others are cross slots, at the end of
// i's list) for rods, histories updated, each touching one added to i's sum and its reaction to
// the partner's. With the arithmetic of cross_pair_contact: an open slot (or one with an inactive
// particle) gets no contact and no history. Returns the number of slots done. Slot by slot: about
// 4 in 5 listed rod pairs do not touch, a branch predicted well enough that the two stages (which
// must keep each slot's closest points between them) were 5 % slower.
inline int cpu_rod_slots(const ParticleView& particles, const NeighborView& lists, const FusedStep& step, int i,
                         int chunk_end, ContactSum& mine) {
    const int count = lists.count[i];
    const int base = slot_of(lists, i, 0);
    const ContactParams& params = step.runs[particles.run[i]].contact;
    const BodyState& a = step.bodies[i].body;
    const bool a_active = is_active_particle(particles, i);
    int k = 0;
    for (; k < count; ++k) {
        const int slot = base + k;
        const int j = lists.partner[slot];
        if (j >= chunk_end) break;
        const BodyState& b = step.bodies[j].body;
        const Approach approach = closest_approach(a, b);
        if (!(approach.touching & a_active & is_active_particle(particles, j))) {
            lists.history[slot] = zero3();
            if (step.record) step.results[slot] = {zero3(), zero3(), 0.0};
            continue;
        }
        add_pair(step, slot, j, a, b, touching_contact(params, a, b, approach, lists.history[slot], step.dt), mine);
    }
    return k;
}

// Cross slot `slot` (owner i) computed for its partner's sum, with the partner's chunk's copy of
// its history: the step of the partner's chunk does so, for all its incoming slots
// (StepSchedule), before any of its particles.
inline void add_incoming(const ParticleView& particles, const NeighborView& lists, const FusedStep& step, int i,
                         int slot, Vec3& history) {
    const int j = lists.partner[slot];
    const ContactOutcome outcome =
        cross_pair_contact(step, other_chunk_body(step, i), step.bodies[j], particles.run[i], history);
    if (outcome.overlap != 0.0)
        add_to_sum(step.sums[j], particles.x[j], -outcome.force_on_a, outcome.point, outcome.overlap);
}

// How many particles ahead of the one being stepped prefetch_particle looks.
constexpr int kPrefetchAhead = 2;

// Asks the caches for what particle i's step will read first and the hardware prefetchers do not
// foresee: its partners' bodies and sums (scattered) and its histories. No effect on any value.
template <bool kCross>
SILO_HD_INLINE void prefetch_particle(const ParticleView& particles, const NeighborView& lists, const FusedStep& step,
                                      int i, int chunk_end) {
    const int base = slot_of(lists, i, 0);
    const int count = lists.count[i];
    for (int k = 0; k < count; ++k) {
        const int j = lists.partner[base + k];
        if (!kCross || j < chunk_end) {
            __builtin_prefetch(&step.bodies[j]);
            __builtin_prefetch(&particles.x[j]);
            __builtin_prefetch(&step.sums[j]);
        } else {
            // A partner in another chunk: i's step reads only its copy (and that chunk's thread
            // writes its body, position and sum: a prefetch would pull those lines away).
            __builtin_prefetch(&other_chunk_body(step, j));
        }
    }
    __builtin_prefetch(&lists.history[base]);
    __builtin_prefetch(&lists.history[base] + 2);
}

// How many incoming slots ahead the rods' incoming pass (cpu_incoming_range) prefetches the
// owners' bodies: the chunk's copies of them (engine/cpu/boundary_bodies.hpp), met in partner
// order and so scattered over the copies. Without the prefetch two threads on rods were no faster
// (docs/decisions/cpu-backend-speed.md).
constexpr int kCrossAhead = 16;

// The rest of particle i's step once its first `own` pair slots are in its sum `mine` (which then
// holds all its reverse entries too): its remaining cross slots (partners beyond the chunk, at the
// end of its list: history updated, result stored when the step records), its walls, gravity,
// then the closing half kick and the first half of the next step with the motion kept in
// registers (kick_and_begin, as the GPU's particle pass); in the last pass of a stretch, which
// begins no step, finish_step's part instead. Returns i's squared end displacement (0 unless
// begun). Compiled for the shape of i's run (kSpheres or kRods).
template <RunShape kShape>
SILO_HD_INLINE double cpu_finish_particle(const ParticleView& particles, const NeighborView& lists,
                                          const FusedStep& step, int i, int own, ContactSum& mine) {
    const int count = lists.count[i];
    const int base = slot_of(lists, i, 0);
    const Vec3 x = particles.x[i];
    for (int slot = base + own; slot < base + count; ++slot) {
        const ContactOutcome outcome = cross_pair_contact(
            step, step.bodies[i], other_chunk_body(step, lists.partner[slot]), particles.run[i], lists.history[slot]);
        if (step.record) store_pair_result(step.results[slot], outcome);
        if (outcome.overlap != 0.0) add_to_sum(mine, x, outcome.force_on_a, outcome.point, outcome.overlap);
    }
    const unsigned listed = step.wall_listed[i];
    // Tested before the call: the compiler keeps cpu_wall_slots out of line, and most particles of
    // a packing (no slot listed, none to drop) would pay its call for nothing.
    if (listed != 0 || step.drop_unlisted) cpu_wall_slots(particles, step.runs, i, listed, step.drop_unlisted, step.dt);
    if (!is_active_particle(particles, i)) {
        particles.max_overlap[i] = 0.0;
        if (!step.begin_next) return 0.0;
        particles.displacement2[i] = 0.0;  // begin_step of a particle no longer active
        pack_body(particles, step.runs, step.next_bodies, i);
        return 0.0;
    }
    const RunParams& params = step.runs[particles.run[i]];
    // No wall slot listed (most of a packing): every one holds no contact, and the sum of i's
    // walls is the zero gather_walls would form.
    const ForceSum walls = listed != 0 ? gather_walls(particles, i, x) : ForceSum{zero3(), zero3(), 0.0};
    const ForceSum forces = total_force(params, mine.F, mine.T, mine.max_overlap, walls);
    if (!step.begin_next) {
        store_and_kick(particles, params, i, forces, step.dt, step.kick);
        return 0.0;
    }
    // One place for begin_motion (it is forced inline: a second copy made the rods' step longer),
    // compiled for this copy's shape only: the sphere's step holds no rotation and loads no
    // quaternion.
    kick_and_begin<kShape>(particles, params, i, forces, load_motion(particles, i), step.dt, step.next_step);
    if constexpr (kShape == RunShape::kSpheres) {
        pack_sphere_motion(particles, step.next_bodies, i);
    } else {
        pack_body(particles, step.runs, step.next_bodies, i);
    }
    return particles.displacement2[i];
}

// The prefetches at the start of particle i's step (chunk ending at chunk_end).
template <bool kCross>
SILO_HD_INLINE void prefetch_ahead_of(const ParticleView& particles, const NeighborView& lists, const FusedStep& step,
                                      int i, int chunk_end) {
    if (i + kPrefetchAhead < chunk_end)
        prefetch_particle<kCross>(particles, lists, step, i + kPrefetchAhead, chunk_end);
}

// A rod's whole step in one go: its sum of reverse entries (all owners below i are done), its own
// pair slots in slot order, then cpu_finish_particle. Out of line with its own register
// allocation: in one step for both shapes, the rods' step took 6 % more instructions.
__attribute__((noinline)) inline double cpu_rod_step(const ParticleView& particles, const NeighborView& lists,
                                                     const FusedStep& step, int i, int chunk_end) {
    prefetch_ahead_of<true>(particles, lists, step, i, chunk_end);
    ContactSum mine = step.sums[i];
    step.sums[i] = {zero3(), zero3(), 0.0};
    const int own = cpu_rod_slots(particles, lists, step, i, chunk_end, mine);
    return cpu_finish_particle<RunShape::kRods>(particles, lists, step, i, own, mine);
}

}  // namespace silo
