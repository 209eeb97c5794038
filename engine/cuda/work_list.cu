#include "engine/cuda/work_list.cuh"

#include "engine/cuda/list_build.cuh"

namespace silo::cuda {
namespace {

__device__ bool is_listed_cell(const ParticleView& particles, const NeighborView& lists, const RunParams* runs,
                               double margin, int i, int column) {
    return column < kWallSlots ? wall_slot_listed(particles, runs, i, column, margin)
                               : column - kWallSlots < lists.count[i];
}

__device__ int4 work_entry(const ParticleView& particles, const NeighborView& lists, int i, int column) {
    if (column < kWallSlots) return make_int4(i, -1 - column, -1, particles.run[i]);
    const int slot = slot_of(lists, i, column - kWallSlots);
    return make_int4(i, slot, lists.partner[slot], particles.run[i]);
}

__device__ int work_chunk() {
    return static_cast<int>((blockIdx.y * gridDim.x + blockIdx.x) * (blockDim.x / 32) + threadIdx.x / 32);
}

// Each warp counts its chunk's listed cells with a ballot; a scan places the chunks, and each
// cell goes to its chunk's start plus its rank in the ballot: the same list whatever the timing.
__global__ void k_work_count(Control control, double limit2, bool always, ParticleView particles, NeighborView lists,
                             const RunParams* runs, double margin, int* chunk_count) {
    if (!always && !rebuild_needed(control, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const unsigned int on = __ballot_sync(
        0xffffffffu, i < lists.n && is_listed_cell(particles, lists, runs, margin, i, static_cast<int>(blockIdx.y)));
    if ((threadIdx.x & 31) == 0) chunk_count[work_chunk()] = __popc(on);
}

__global__ void k_work_fill(Control control, double limit2, bool always, ParticleView particles, NeighborView lists,
                            const RunParams* runs, double margin, const int* chunk_start, int4* work) {
    if (!always && !rebuild_needed(control, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const int column = static_cast<int>(blockIdx.y);
    const bool mine = i < lists.n && is_listed_cell(particles, lists, runs, margin, i, column);
    const unsigned int on = __ballot_sync(0xffffffffu, mine);
    const unsigned int lane = threadIdx.x & 31;
    if (mine) {
        work[chunk_start[work_chunk()] + __popc(on & ((1u << lane) - 1u))] = work_entry(particles, lists, i, column);
    } else if (i < lists.n && column < kWallSlots) {
        drop_wall_slot(particles, i, column);
    }
}

}  // namespace

void launch_work_list(const DeviceState& device, double limit2, double margin, bool always, cudaStream_t stream) {
    const NeighborView lists = device.lists();
    const ParticleView particles = device.particles();
    const dim3 table(blocks_for(device.n()), contact_columns(lists));
    k_work_count<<<table, kThreads, 0, stream>>>(device.control(), limit2, always, particles, lists, device.runs(),
                                                 margin, device.work_chunk_count());
    launch_exclusive_scan(device.control(), limit2, always, device.work_chunk_count(), device.work_chunk_start(),
                          nullptr, device.work_chunks(), stream);
    k_work_fill<<<table, kThreads, 0, stream>>>(device.control(), limit2, always, particles, lists, device.runs(),
                                                margin, device.work_chunk_start(), device.work());
    check(cudaGetLastError(), "work list");
}

}  // namespace silo::cuda
