#include "engine/cuda/list_build.cuh"

#include <algorithm>

#include "engine/core/neighbor_kernels.hpp"

namespace silo::cuda {
namespace {

constexpr int kScanThreads = 1024;

__global__ void k_rb_clear(Control control, double limit2, int* cell_count, int ncells) {
    if (!rebuild_needed(control, limit2)) return;
    for (int k = blockIdx.x * blockDim.x + threadIdx.x; k < ncells; k += gridDim.x * blockDim.x)
        cell_count[k] = 0;
}

__global__ void k_rb_count(Control control, double limit2, ParticleView particles, const RunParams* runs,
                           CellGridView grid, int* cell_count) {
    if (!rebuild_needed(control, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= particles.n) return;
    const int cell = cell_of(particles, runs, grid, i);
    grid.particle_cell[i] = cell;
    if (cell >= 0) atomicAdd(&cell_count[cell], 1);
}

// In one block: the grid's cells and the work list's chunks are a few thousand to a few hundred
// thousand, scanned once per rebuild.
__global__ void k_rb_scan(Control control, double limit2, bool always, const int* cell_count, int* cell_start,
                          int* cursor, int ncells) {
    if (!always && !rebuild_needed(control, limit2)) return;
    __shared__ int partial[kScanThreads];
    const int per = (ncells + kScanThreads - 1) / kScanThreads;
    const int lo = threadIdx.x * per;
    const int hi = min(ncells, lo + per);
    int sum = 0;
    for (int k = lo; k < hi; ++k) sum += cell_count[k];
    partial[threadIdx.x] = sum;
    __syncthreads();
    if (threadIdx.x == 0) {
        int run = 0;
        for (int t = 0; t < kScanThreads; ++t) {
            const int v = partial[t];
            partial[t] = run;
            run += v;
        }
        cell_start[ncells] = run;
    }
    __syncthreads();
    int run = partial[threadIdx.x];
    for (int k = lo; k < hi; ++k) {
        cell_start[k] = run;
        if (cursor) cursor[k] = run;
        run += cell_count[k];
    }
}

// Order inside a cell depends on the atomics, but lists are sorted afterwards: the results do not.
__global__ void k_rb_fill(Control control, double limit2, int n, CellGridView grid, int* cursor) {
    if (!rebuild_needed(control, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const int cell = grid.particle_cell[i];
    if (cell >= 0) grid.cell_particles[atomicAdd(&cursor[cell], 1)] = i;
}

__global__ void k_rb_half(Control control, double limit2, ParticleView particles, const RunParams* runs,
                          CellGridView grid, NeighborView old, NeighborView lists, double skin) {
    if (!rebuild_needed(control, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < particles.n) build_half_list(particles, runs, grid, old, lists, skin, i);
}

__global__ void k_rb_copy(Control control, double limit2, NeighborView from, NeighborView to) {
    if (!rebuild_needed(control, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= from.n) return;
    const int cnt = from.count[i];
    to.count[i] = cnt;
    for (int k = 0; k < cnt; ++k) {
        const int slot = slot_of(from, i, k);
        to.partner[slot] = from.partner[slot];
        to.history[slot] = from.history[slot];
    }
}

__global__ void k_rb_reverse(Control control, double limit2, ParticleView particles, const RunParams* runs,
                             CellGridView grid, NeighborView lists) {
    if (!rebuild_needed(control, limit2)) return;
    const int j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j < particles.n) build_reverse_list(particles, runs, grid, lists, j);
}

}  // namespace

void launch_exclusive_scan(Control control, double limit2, bool always, const int* counts, int* starts, int* cursor,
                           int n, cudaStream_t stream) {
    k_rb_scan<<<1, kScanThreads, 0, stream>>>(control, limit2, always, counts, starts, cursor, n);
}

void launch_list_rebuild(const DeviceState& device, double limit2, double skin, cudaStream_t stream) {
    const int b = blocks_for(device.n());
    const Control control = device.control();
    const ParticleView particles = device.particles();
    const NeighborView lists = device.lists();
    const CellGridView& grid = device.grid();
    const int ncells = device.ncells();
    k_rb_clear<<<std::max(1, std::min(1024, (ncells + kThreads - 1) / kThreads)), kThreads, 0, stream>>>(
        control, limit2, device.cell_count(), ncells);
    k_rb_count<<<b, kThreads, 0, stream>>>(control, limit2, particles, device.runs(), grid, device.cell_count());
    launch_exclusive_scan(control, limit2, false, device.cell_count(), grid.cell_start, device.cell_cursor(), ncells,
                          stream);
    k_rb_fill<<<b, kThreads, 0, stream>>>(control, limit2, device.n(), grid, device.cell_cursor());
    k_rb_half<<<b, kThreads, 0, stream>>>(control, limit2, particles, device.runs(), grid, lists, device.build_lists(),
                                          skin);
    k_rb_copy<<<b, kThreads, 0, stream>>>(control, limit2, device.build_lists(), lists);
    k_rb_reverse<<<b, kThreads, 0, stream>>>(control, limit2, particles, device.runs(), grid, lists);
}

}  // namespace silo::cuda
