// The contact pass's work list. The pass is a table of n rows (particles) and kWallSlots +
// capacity columns: columns 0 .. kWallSlots - 1 are particle i's wall slots (their long chains
// start first instead of trailing the pass), column kWallSlots + k its pair slot k (k-major like
// the lists, so that a warp works on neighbouring memory and the expensive contact geometry is
// spread over many threads). The work list holds the cells that may hold a contact before the
// next rebuild: the pair slots k < count[i] and the wall slots within reach (wall_slot_listed;
// about one particle in eight of a packing has any), in table order, rebuilt after each list
// rebuild. A walk over the whole table left about half of each warp idle (lists are shorter than
// the capacity; docs/decisions/cuda-step-scheme.md).
#pragma once

#include <cuda_runtime.h>

#include "engine/core/step_kernels.hpp"
#include "engine/cuda/device_state.cuh"

namespace silo::cuda {

__host__ __device__ inline int contact_columns(const NeighborView& lists) { return kWallSlots + lists.capacity; }

// Warp-sized chunks of the table (32 cells of one column) that the list is built from.
__host__ __device__ inline int work_chunks(const NeighborView& lists, int particle_blocks, int threads) {
    return contact_columns(lists) * particle_blocks * (threads / 32);
}

// What the contact pass walks: the entries, and their number (on the device, set by the build).
struct ContactWork {
    const int4* cell = nullptr;
    const int* size = nullptr;
};

// One entry: {i, pair slot, partner, i's run} of a pair, or {i, -1 - k, -1, i's run} of i's wall
// slot k, read from the list when it was built: the pass starts every load of the contact at once
// instead of after the count, the partner and the run index.
__device__ inline void contact_entry(const ParticleView& particles, const NeighborView& lists, const RunParams* runs,
                                     int4 entry, double dt) {
    if (entry.y < 0) {
        wall_slot_force(particles, runs, entry.x, -1 - entry.y, entry.w, dt);
    } else {
        pair_force(particles, lists, runs, entry.x, entry.z, entry.y, entry.w, dt);
    }
}

// Builds the work list of the current lists on `stream`: always (lists not built by the rebuild
// kernels: upload, overflow retry), or only where a rebuild is due. Wall slots left out are set
// to what they would compute until the next build (drop_wall_slot).
void launch_work_list(const DeviceState& device, double limit2, double margin, bool always, cudaStream_t stream);

inline ContactWork contact_work(const DeviceState& device) {
    return {device.work(), device.work_chunk_start() + device.work_chunks()};
}

}  // namespace silo::cuda
