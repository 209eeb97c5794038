// The sphere steps of the CPU backend's pass (engine/cpu/cpu_step.hpp) in blocks of owners: the
// block's touching pairs listed, their contact law in lanes (engine/cpu/sphere_lanes.hpp), then
// owner by owner its sum in the one-pass order and its step finished; and a chunk's incoming
// sphere slots the same way. Each compiled for the build's baseline and for AVX2 without FMA.
#pragma once

#include "engine/cpu/cpu_step.hpp"
#include "engine/cpu/sphere_lanes.hpp"

namespace silo {

// How many owners cpu_sphere_block steps together: their touching pairs (about two each) fill the
// lanes of the contact law.
constexpr int kBlockOwners = 16;

// Lists the pair `key` (owner i at xi, partner j at xj, both active or not) for the lanes when the
// spheres touch, without a branch on it: pairs[pair_count] is written either way and pair_count advances only when
// touching; an open pair's history is dropped.
SILO_HD_INLINE void list_if_touching(TouchingPair* pairs, int& pair_count, int key, int i, int j, Vec3 xi, Vec3 xj,
                                     double reach, bool active, Vec3& history) {
    const bool touching = within_reach(norm2(xi - xj), reach) & active;
    pairs[pair_count] = {key, i, j};
    pair_count += touching;
    const Vec3 h = history;
    history = touching ? h : zero3();
}

// Appends particle i's touching sphere slots to pairs[pair_count...], in slot order; an open slot (or one
// with an inactive particle) gets no history, and no result when the step records. The partners in
// i's chunk (below chunk_end) have not begun the next step, so their positions and states are read
// where they are; those beyond (the cross slots, at the end of the list) from the chunk's copies of
// their bodies at the step's start, as their chunk's thread moves them on. Returns the number of slots (all of
// them). Branch-free: about half the slots of a sphere packing touch, and which half is random (a
// branch on it was mispredicted about every other slot).
template <bool kCross>
SILO_HD_INLINE int list_touching_spheres(const ParticleView& particles, const NeighborView& lists,
                                         const FusedStep& step, int i, int chunk_end, TouchingPair* pairs,
                                         int& pair_count) {
    const int base = slot_of(lists, i, 0);
    const int own = own_slot_count(lists, base, lists.count[i], chunk_end);
    const Vec3 x = step.bodies[i].body.x;
    const double r = step.bodies[i].body.radius;
    const double reach = r + r;  // partners are of i's run: the same radius (sphere_approach's sum)
    const bool active = is_active_particle(particles, i);
    for (int slot = base; slot < base + own; ++slot) {
        const int j = lists.partner[slot];
        list_if_touching(pairs, pair_count, slot, i, j, x, particles.x[j], reach,
                         active & is_active_particle(particles, j), lists.history[slot]);
        if (step.record) step.results[slot] = {zero3(), zero3(), 0.0};
    }
    if constexpr (!kCross) return own;
    const int count = lists.count[i];
    for (int slot = base + own; slot < base + count; ++slot) {
        const int j = lists.partner[slot];
        const PackedBody& b = other_chunk_body(step, j);
        list_if_touching(pairs, pair_count, slot, i, j, x, b.body.x, reach, active & (b.active != 0),
                         lists.history[slot]);
        if (step.record) step.results[slot] = {zero3(), zero3(), 0.0};
    }
    return count;
}

// The steps of owners i0 ... i1 - 1 (spheres of one run), in three stages: every owner's touching
// pairs listed (list_touching_spheres), their contact law in lanes (sphere_contacts_in_lanes), then
// owner by owner in ascending order its sum formed in the one-pass order (engine/cpu/cpu_step.hpp:
// reverse entries, then its pairs in slot order, each reaction added to the partner's sum) and its
// step finished. The contact law of the whole block sees the bodies of the step's start: no owner of
// the block reads the body of one below it, and none is finished before the law is done. Returns
// the largest squared end displacement.
template <bool kCross>
SILO_HD_INLINE double sphere_block_steps(const ParticleView& particles, const NeighborView& lists,
                                         const FusedStep& step, int i0, int i1, int chunk_end,
                                         SphereBlockScratch& scratch) {
    int own[kBlockOwners], pair_end[kBlockOwners];
    TouchingPair* pairs = scratch.pairs.data();
    int pair_count = 0;
    for (int i = i0; i < i1; ++i) {
        prefetch_ahead_of<kCross>(particles, lists, step, i, chunk_end);
        own[i - i0] = list_touching_spheres<kCross>(particles, lists, step, i, chunk_end, pairs, pair_count);
        pair_end[i - i0] = pair_count;
    }
    const auto owner_body = [&step](int k) -> const BodyState& { return step.bodies[k].body; };
    const auto partner_body = [&step, chunk_end](int k) -> const BodyState& {
        return kCross && k >= chunk_end ? other_chunk_body(step, k).body : step.bodies[k].body;
    };
    SphereLaneRows& rows = scratch.rows;
    gather_sphere_pairs(owner_body, partner_body, lists.history, pairs, pair_count, rows);
    // Partners are of the owner's run, and the block's owners of one run: one radius.
    sphere_contacts_in_lanes(step.runs[particles.run[i0]].contact, step.bodies[i0].body.radius, pair_count, step.dt,
                             rows);
    using R = SphereLaneRows;
    double worst = 0.0;
    int u = 0;
    for (int i = i0; i < i1; ++i) {
        ContactSum mine = step.sums[i];
        step.sums[i] = {zero3(), zero3(), 0.0};
        for (; u < pair_end[i - i0]; ++u) {
            const double* col = rows.column(u);
            const Vec3 force = get3(col, R::kForce);
            const double overlap = col[R::kOverlap * kLanes];
            mine.F += force;
            mine.T += get3(col, R::kTorqueOwner);
            mine.max_overlap = larger(mine.max_overlap, overlap);
            // A partner beyond the chunk gets its reaction from its own chunk (cpu_incoming_range).
            if (!kCross || pairs[u].partner < chunk_end) {
                ContactSum& theirs = step.sums[pairs[u].partner];
                theirs.F += -force;
                theirs.T += get3(col, R::kTorquePartner);
                theirs.max_overlap = larger(theirs.max_overlap, overlap);
            }
            lists.history[pairs[u].slot] = get3(col, R::kHistory);
            if (step.record) step.results[pairs[u].slot] = {force, get3(col, R::kPoint), overlap};
        }
        const double d2 = cpu_finish_particle<RunShape::kSpheres>(particles, lists, step, i, own[i - i0], mine);
        worst = worst < d2 ? d2 : worst;
    }
    return worst;
}

// sphere_block_steps for any x86-64 (the build's baseline, SSE: each lane operation takes two
// instructions), and compiled for AVX2 without FMA (one instruction; no multiply-add, so the same
// bits) where the CPU has it (CpuVectors).
template <bool kCross>
__attribute__((noinline)) double cpu_sphere_block(const ParticleView& particles, const NeighborView& lists,
                                                  const FusedStep& step, int i0, int i1, int chunk_end,
                                                  SphereBlockScratch& scratch) {
    return sphere_block_steps<kCross>(particles, lists, step, i0, i1, chunk_end, scratch);
}
template <bool kCross>
__attribute__((noinline, target("avx2"))) double cpu_sphere_block_avx2(const ParticleView& particles,
                                                                       const NeighborView& lists, const FusedStep& step,
                                                                       int i0, int i1, int chunk_end,
                                                                       SphereBlockScratch& scratch) {
    return sphere_block_steps<kCross>(particles, lists, step, i0, i1, chunk_end, scratch);
}

// cpu_sphere_block with the instructions of step.vectors, compiled with or without the cross slots'
// tests (the last chunk, the whole pass with one thread, has none).
inline double cpu_sphere_block_of(const ParticleView& particles, const NeighborView& lists, const FusedStep& step,
                                  int i0, int i1, int chunk_end, SphereBlockScratch& scratch) {
    const bool cross = chunk_end < particles.n;
    if (step.vectors == CpuVectors::kAvx2)
        return cross ? cpu_sphere_block_avx2<true>(particles, lists, step, i0, i1, chunk_end, scratch)
                     : cpu_sphere_block_avx2<false>(particles, lists, step, i0, i1, chunk_end, scratch);
    return cross ? cpu_sphere_block<true>(particles, lists, step, i0, i1, chunk_end, scratch)
                 : cpu_sphere_block<false>(particles, lists, step, i0, i1, chunk_end, scratch);
}

// Incoming slots `first` ... `last` - 1 of a chunk (StepSchedule: owners[c], slots[c], the chunk's
// copies of their histories history[c]), all of one sphere run, their reactions added to the
// partners' sums in that order, in lanes as the owners' chunks compute them (list_touching_spheres,
// sphere_block_steps): the same bits as add_incoming.
SILO_HD_INLINE void sphere_incoming_steps(const ParticleView& particles, const NeighborView& lists,
                                          const FusedStep& step, const int* owners, const int* slots, Vec3* history,
                                          int first, int last, SphereBlockScratch& scratch) {
    TouchingPair* pairs = scratch.pairs.data();
    const int room = static_cast<int>(scratch.pairs.size());
    const int run = particles.run[owners[first]];
    const double r = other_chunk_body(step, owners[first]).body.radius;
    const double reach = r + r;
    const auto owner_body = [&step](int k) -> const BodyState& { return other_chunk_body(step, k).body; };
    const auto partner_body = [&step](int k) -> const BodyState& { return step.bodies[k].body; };
    using R = SphereLaneRows;
    for (int c0 = first; c0 < last; c0 += room) {
        const int c1 = last - c0 < room ? last : c0 + room;
        int pair_count = 0;
        for (int c = c0; c < c1; ++c) {
            const int i = owners[c], j = lists.partner[slots[c]];
            const PackedBody& a = other_chunk_body(step, i);
            const PackedBody& b = step.bodies[j];
            list_if_touching(pairs, pair_count, c, i, j, a.body.x, b.body.x, reach, (a.active != 0) & (b.active != 0),
                             history[c]);
        }
        SphereLaneRows& rows = scratch.rows;
        gather_sphere_pairs(owner_body, partner_body, history, pairs, pair_count, rows);
        sphere_contacts_in_lanes(step.runs[run].contact, r, pair_count, step.dt, rows);
        for (int u = 0; u < pair_count; ++u) {
            const double* col = rows.column(u);
            const double overlap = col[R::kOverlap * kLanes];
            ContactSum& theirs = step.sums[pairs[u].partner];
            theirs.F += -get3(col, R::kForce);
            theirs.T += get3(col, R::kTorquePartner);
            theirs.max_overlap = larger(theirs.max_overlap, overlap);
            history[pairs[u].slot] = get3(col, R::kHistory);
        }
    }
}
__attribute__((noinline)) inline void cpu_sphere_incoming(const ParticleView& particles, const NeighborView& lists,
                                                          const FusedStep& step, const int* owners, const int* slots,
                                                          Vec3* history, int first, int last,
                                                          SphereBlockScratch& scratch) {
    sphere_incoming_steps(particles, lists, step, owners, slots, history, first, last, scratch);
}
__attribute__((noinline, target("avx2"))) inline void cpu_sphere_incoming_avx2(
    const ParticleView& particles, const NeighborView& lists, const FusedStep& step, const int* owners,
    const int* slots, Vec3* history, int first, int last, SphereBlockScratch& scratch) {
    sphere_incoming_steps(particles, lists, step, owners, slots, history, first, last, scratch);
}

}  // namespace silo
