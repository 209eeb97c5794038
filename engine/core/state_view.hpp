// Raw-pointer views of the simulation arrays (structure of arrays). The same views are filled with
// host pointers by the CPU backend and with device pointers by the CUDA backend, and are what the
// step kernels in step_kernels.hpp read and write.
#pragma once

#include <cstdint>

#include "engine/physics/body.hpp"
#include "engine/physics/vec3.hpp"
#include "engine/physics/walls.hpp"

namespace silo {

enum ParticleStatus : std::uint8_t { kActive = 1, kExited = 2 };

struct ParticleView {
    int n = 0;
    Vec3* x = nullptr;      // centre (run-local coordinates)
    Vec3* v = nullptr;      // velocity
    Quat* q = nullptr;      // orientation, body -> space
    Vec3* L = nullptr;      // angular momentum, space frame
    Vec3* F = nullptr;      // force of the last evaluation
    Vec3* T = nullptr;      // torque of the last evaluation
    Vec3* axis = nullptr;   // body axis in space (derived from q, cached)
    Vec3* omega = nullptr;  // angular velocity (derived from L and q, cached)
    int* run = nullptr;     // index of the run the particle belongs to
    std::uint8_t* status = nullptr;
    std::int64_t* exit_step = nullptr;  // step at which it left through the orifice, -1 if not
    Vec3* exit_velocity = nullptr;
    Vec3* ref_end0 = nullptr;  // end points at the last neighbour-list build
    Vec3* ref_end1 = nullptr;
    double* displacement2 = nullptr;  // squared largest end displacement since that build
    double* max_overlap = nullptr;    // largest overlap of this particle in the last evaluation
    // Wall slot k of particle i at i * kWallSlots + k: its tangential history, and this
    // evaluation's results stored like a pair slot's (force and point only where touching).
    Vec3* wall_history = nullptr;
    double* wall_overlap = nullptr;
    Vec3* wall_force = nullptr;
    Vec3* wall_point = nullptr;
};

// Half neighbour list: for particle i the partners j > i within reach + skin, sorted by j, with
// one tangential history and one force result per slot. The reverse list of particle j names the
// slots (i, k) in which j is the partner, sorted by i, so that forces are gathered in a fixed
// order without atomics.
//
// Slot k of particle i lives at i * stride_i + k * stride_k: the CPU keeps a particle's slots
// together (stride_i = capacity, stride_k = 1), the GPU keeps slot k of all particles together
// (stride_i = 1, stride_k = n) so that a warp's accesses coalesce.
struct NeighborView {
    int n = 0;
    int capacity = 0;  // slots per particle in both lists
    int stride_i = 0;
    int stride_k = 1;
    int* count = nullptr;
    int* partner = nullptr;  // n * capacity
    Vec3* history = nullptr;
    Vec3* pair_force = nullptr;  // on the lower-index particle
    Vec3* pair_point = nullptr;  // contact point: the gather takes each body's torque from it
    double* pair_overlap = nullptr;
    int* reverse_count = nullptr;
    int* reverse_slot = nullptr;  // n * capacity, slot index i * capacity + k
    int* overflow = nullptr;      // set to 1 when a list did not fit
};

// Uniform cell grid over the (offset) positions of all runs; cells are cubes of side >= the
// largest interaction range (L + skin), so candidates lie in the 27 surrounding cells.
struct CellGridView {
    Vec3 origin{};
    double cell_size = 0.0;
    int nx = 0, ny = 0, nz = 0;
    int* cell_start = nullptr;  // ncells + 1 offsets into cell_particles
    int* cell_particles = nullptr;
    int* particle_cell = nullptr;  // cell of each particle, -1 if inactive
};

SILO_HD int slot_of(const NeighborView& lists, int i, int k) { return i * lists.stride_i + k * lists.stride_k; }

// The particle a slot index belongs to (either layout).
SILO_HD int slot_owner(const NeighborView& lists, int slot) {
    return lists.stride_k == 1 ? slot / lists.stride_i : slot % lists.stride_k;
}

SILO_HD bool is_active_particle(const ParticleView& particles, int i) { return (particles.status[i] & kActive) != 0; }

SILO_HD void end_points(Vec3 x, Vec3 axis, double half_axis, Vec3& end0, Vec3& end1) {
    end0 = x - half_axis * axis;
    end1 = x + half_axis * axis;
}

}  // namespace silo
