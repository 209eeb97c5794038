#include "engine/cuda/work_list.cuh"

#include "engine/cuda/list_build.cuh"

namespace silo::cuda {
namespace {

__device__ bool is_listed_cell(const ParticleView& p, const NeighborView& nb, const RunParams* runs, double margin,
                               int i, int column) {
    return column < kWallSlots ? wall_slot_listed(p, runs, i, column, margin) : column - kWallSlots < nb.count[i];
}

__device__ int4 work_entry(const ParticleView& p, const NeighborView& nb, int i, int column) {
    if (column < kWallSlots) return make_int4(i, -1 - column, -1, p.run[i]);
    const int slot = slot_of(nb, i, column - kWallSlots);
    return make_int4(i, slot, nb.partner[slot], p.run[i]);
}

__device__ int work_chunk() {
    return static_cast<int>((blockIdx.y * gridDim.x + blockIdx.x) * (blockDim.x / 32) + threadIdx.x / 32);
}

// Each warp counts its chunk's listed cells with a ballot; a scan places the chunks, and each
// cell goes to its chunk's start plus its rank in the ballot: the same list whatever the timing.
__global__ void k_work_count(Control c, double limit2, bool always, ParticleView p, NeighborView nb, const RunParams* runs,
                             double margin, int* chunk_count) {
    if (!always && !rebuild_needed(c, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const unsigned int on =
        __ballot_sync(0xffffffffu, i < nb.n && is_listed_cell(p, nb, runs, margin, i, static_cast<int>(blockIdx.y)));
    if ((threadIdx.x & 31) == 0) chunk_count[work_chunk()] = __popc(on);
}

__global__ void k_work_fill(Control c, double limit2, bool always, ParticleView p, NeighborView nb, const RunParams* runs,
                            double margin, const int* chunk_start, int4* work) {
    if (!always && !rebuild_needed(c, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const int column = static_cast<int>(blockIdx.y);
    const bool mine = i < nb.n && is_listed_cell(p, nb, runs, margin, i, column);
    const unsigned int on = __ballot_sync(0xffffffffu, mine);
    const unsigned int lane = threadIdx.x & 31;
    if (mine) {
        work[chunk_start[work_chunk()] + __popc(on & ((1u << lane) - 1u))] = work_entry(p, nb, i, column);
    } else if (i < nb.n && column < kWallSlots) {
        drop_wall_slot(p, i, column);
    }
}

}  // namespace

void launch_work_list(const DeviceState& d, double limit2, double margin, bool always, cudaStream_t st) {
    const NeighborView nb = d.lists();
    const ParticleView p = d.particles();
    const dim3 table(blocks_for(d.n()), contact_columns(nb));
    k_work_count<<<table, kThreads, 0, st>>>(d.control(), limit2, always, p, nb, d.runs(), margin, d.work_chunk_count());
    launch_exclusive_scan(d.control(), limit2, always, d.work_chunk_count(), d.work_chunk_start(), nullptr,
                          d.work_chunks(), st);
    k_work_fill<<<table, kThreads, 0, st>>>(d.control(), limit2, always, p, nb, d.runs(), margin, d.work_chunk_start(),
                                            d.work());
    check(cudaGetLastError(), "work list");
}

}  // namespace silo::cuda
