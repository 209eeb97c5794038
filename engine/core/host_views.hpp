// Views of a host SimState for the shared kernels, in the state's own layout (a particle's list
// slots together: the CPU backend steps in it, the CUDA backend transposes it on upload). The
// per-step scratch (displacements, pair results) is owned by the caller.
#pragma once

#include "engine/core/sim_state.hpp"

namespace silo {

// This evaluation's wall-slot results (n * kWallSlots each, ParticleView::wall_overlap ...).
struct HostWallResults {
    std::vector<double> overlap;
    std::vector<Vec3> force, point;
    void assign(std::size_t particles) {
        overlap.assign(particles * kWallSlots, 0.0);
        for (auto* v : {&force, &point}) v->assign(particles * kWallSlots, zero3());
    }
};

inline ParticleView host_particle_view(SimState& state, double* displacement2, double* max_overlap,
                                       HostWallResults& walls) {
    ParticleView particles;
    particles.n = state.size();
    particles.x = state.x.data();
    particles.v = state.v.data();
    particles.q = state.q.data();
    particles.L = state.L.data();
    particles.F = state.F.data();
    particles.T = state.T.data();
    particles.axis = state.axis.data();
    particles.omega = state.omega.data();
    particles.run = state.run.data();
    particles.status = state.status.data();
    particles.exit_step = state.exit_step.data();
    particles.exit_velocity = state.exit_velocity.data();
    particles.ref_end0 = state.ref_end0.data();
    particles.ref_end1 = state.ref_end1.data();
    particles.displacement2 = displacement2;
    particles.max_overlap = max_overlap;
    particles.wall_history = state.wall_history.data();
    particles.wall_overlap = walls.overlap.data();
    particles.wall_force = walls.force.data();
    particles.wall_point = walls.point.data();
    return particles;
}

struct PairScratch {
    Vec3* force;
    Vec3* point;
    double* overlap;
    int* overflow;
};

// Pair-slot results stored per slot for a later gather (the shared kernels' own loops; the CPU
// backend's step needs none), sized to the lists.
struct HostPairResults {
    std::vector<Vec3> force, point;
    std::vector<double> overlap;
    void assign(std::size_t slots) {
        force.assign(slots, zero3());
        point.assign(slots, zero3());
        overlap.assign(slots, 0.0);
    }
    PairScratch scratch(int* overflow) { return {force.data(), point.data(), overlap.data(), overflow}; }
};

inline NeighborView host_neighbor_view(SimState& state, const PairScratch& scratch) {
    NeighborView lists;
    lists.n = state.size();
    lists.capacity = state.capacity;
    lists.stride_i = state.capacity;
    lists.stride_k = 1;
    lists.count = state.count.data();
    lists.partner = state.partner.data();
    lists.history = state.history.data();
    lists.pair_force = scratch.force;
    lists.pair_overlap = scratch.overlap;
    lists.pair_point = scratch.point;
    lists.reverse_count = state.reverse_count.data();
    lists.reverse_slot = state.reverse_slot.data();
    lists.overflow = scratch.overflow;
    return lists;
}

// The previous lists (moved out of the state before a rebuild), read for history carry-over.
inline NeighborView host_old_lists_view(int n, int capacity, std::vector<int>& count, std::vector<int>& partner,
                                        std::vector<Vec3>& history) {
    NeighborView old;
    old.n = n;
    old.capacity = capacity;
    old.stride_i = capacity;
    old.stride_k = 1;
    old.count = count.empty() ? nullptr : count.data();
    old.partner = partner.data();
    old.history = history.data();
    return old;
}

}  // namespace silo
