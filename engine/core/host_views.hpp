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

inline ParticleView host_particle_view(SimState& s, double* displacement2, double* max_overlap,
                                       HostWallResults& walls) {
    ParticleView p;
    p.n = s.size();
    p.x = s.x.data();
    p.v = s.v.data();
    p.q = s.q.data();
    p.L = s.L.data();
    p.F = s.F.data();
    p.T = s.T.data();
    p.axis = s.axis.data();
    p.omega = s.omega.data();
    p.run = s.run.data();
    p.status = s.status.data();
    p.exit_step = s.exit_step.data();
    p.exit_velocity = s.exit_velocity.data();
    p.ref_end0 = s.ref_end0.data();
    p.ref_end1 = s.ref_end1.data();
    p.displacement2 = displacement2;
    p.max_overlap = max_overlap;
    p.wall_history = s.wall_history.data();
    p.wall_overlap = walls.overlap.data();
    p.wall_force = walls.force.data();
    p.wall_point = walls.point.data();
    return p;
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

inline NeighborView host_neighbor_view(SimState& s, const PairScratch& scratch) {
    NeighborView nb;
    nb.n = s.size();
    nb.capacity = s.capacity;
    nb.stride_i = s.capacity;
    nb.stride_k = 1;
    nb.count = s.count.data();
    nb.partner = s.partner.data();
    nb.history = s.history.data();
    nb.pair_force = scratch.force;
    nb.pair_overlap = scratch.overlap;
    nb.pair_point = scratch.point;
    nb.reverse_count = s.reverse_count.data();
    nb.reverse_slot = s.reverse_slot.data();
    nb.overflow = scratch.overflow;
    return nb;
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
