#include "engine/cuda/list_build.cuh"

#include <algorithm>

#include "engine/core/neighbor_kernels.hpp"

namespace silo::cuda {
namespace {

constexpr int kScanThreads = 1024;

__global__ void k_rb_clear(Control c, double limit2, int* cell_count, int ncells) {
    if (!rebuild_needed(c, limit2)) return;
    for (int k = blockIdx.x * blockDim.x + threadIdx.x; k < ncells; k += gridDim.x * blockDim.x)
        cell_count[k] = 0;
}

__global__ void k_rb_count(Control c, double limit2, ParticleView p, const RunParams* runs,
                           CellGridView g, int* cell_count) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= p.n) return;
    const int cell = cell_of(p, runs, g, i);
    g.particle_cell[i] = cell;
    if (cell >= 0) atomicAdd(&cell_count[cell], 1);
}

// In one block: the grid's cells and the work list's chunks are a few thousand to a few hundred
// thousand, scanned once per rebuild.
__global__ void k_rb_scan(Control c, double limit2, bool always, const int* cell_count, int* cell_start,
                          int* cursor, int ncells) {
    if (!always && !rebuild_needed(c, limit2)) return;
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
__global__ void k_rb_fill(Control c, double limit2, int n, CellGridView g, int* cursor) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const int cell = g.particle_cell[i];
    if (cell >= 0) g.cell_particles[atomicAdd(&cursor[cell], 1)] = i;
}

__global__ void k_rb_half(Control c, double limit2, ParticleView p, const RunParams* runs,
                          CellGridView g, NeighborView old, NeighborView nb, double skin) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < p.n) build_half_list(p, runs, g, old, nb, skin, i);
}

__global__ void k_rb_copy(Control c, double limit2, NeighborView from, NeighborView to) {
    if (!rebuild_needed(c, limit2)) return;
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

__global__ void k_rb_reverse(Control c, double limit2, ParticleView p, const RunParams* runs,
                             CellGridView g, NeighborView nb) {
    if (!rebuild_needed(c, limit2)) return;
    const int j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j < p.n) build_reverse_list(p, runs, g, nb, j);
}

}  // namespace

void launch_exclusive_scan(Control c, double limit2, bool always, const int* counts, int* starts, int* cursor, int n,
                           cudaStream_t st) {
    k_rb_scan<<<1, kScanThreads, 0, st>>>(c, limit2, always, counts, starts, cursor, n);
}

void launch_list_rebuild(const DeviceState& d, double limit2, double skin, cudaStream_t st) {
    const int b = blocks_for(d.n());
    const Control c = d.control();
    const ParticleView p = d.particles();
    const NeighborView nb = d.lists();
    const CellGridView& g = d.grid();
    const int ncells = d.ncells();
    k_rb_clear<<<std::max(1, std::min(1024, (ncells + kThreads - 1) / kThreads)), kThreads, 0, st>>>(c, limit2, d.cell_count(), ncells);
    k_rb_count<<<b, kThreads, 0, st>>>(c, limit2, p, d.runs(), g, d.cell_count());
    launch_exclusive_scan(c, limit2, false, d.cell_count(), g.cell_start, d.cell_cursor(), ncells, st);
    k_rb_fill<<<b, kThreads, 0, st>>>(c, limit2, d.n(), g, d.cell_cursor());
    k_rb_half<<<b, kThreads, 0, st>>>(c, limit2, p, d.runs(), g, nb, d.build_lists(), skin);
    k_rb_copy<<<b, kThreads, 0, st>>>(c, limit2, d.build_lists(), nb);
    k_rb_reverse<<<b, kThreads, 0, st>>>(c, limit2, p, d.runs(), g, nb);
}

}  // namespace silo::cuda
