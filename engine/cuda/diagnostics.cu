#include "engine/cuda/diagnostics.cuh"

#include "engine/core/diagnostics_sum.hpp"

namespace silo::cuda {
namespace {

constexpr int kDiagnosticsThreads = 256;

// One block per run, over that run's particles [bounds[k], bounds[k + 1]): strided per-thread
// sums, then a fixed tree.
__global__ void k_diagnostics(ParticleView p, NeighborView nb, const RunParams* runs, const int* bounds,
                              Diagnostics* out) {
    // Raw storage: a __shared__ array cannot run Diagnostics' member initializers.
    __shared__ alignas(Diagnostics) unsigned char storage[kDiagnosticsThreads * sizeof(Diagnostics)];
    Diagnostics* sh = reinterpret_cast<Diagnostics*>(storage);
    Diagnostics d;
    for (int i = bounds[blockIdx.x] + threadIdx.x; i < bounds[blockIdx.x + 1]; i += blockDim.x) {
        int touching = 0;
        for (int k = 0; k < nb.count[i]; ++k) touching += nb.pair_overlap[slot_of(nb, i, k)] > 0.0;
        add_particle_diagnostics(d, p, runs, i, touching);
    }
    sh[threadIdx.x] = d;
    __syncthreads();
    for (int stride = blockDim.x / 2; stride > 0; stride >>= 1) {
        if (threadIdx.x < stride) add_diagnostics(sh[threadIdx.x], sh[threadIdx.x + stride]);
        __syncthreads();
    }
    if (threadIdx.x == 0) out[blockIdx.x] = sh[0];
}

}  // namespace

std::vector<Diagnostics> run_diagnostics(const DeviceState& d, DeviceBuffer<Diagnostics>& out, cudaStream_t st) {
    out.resize(d.nruns());
    k_diagnostics<<<d.nruns(), kDiagnosticsThreads, 0, st>>>(d.particles(), d.lists(), d.runs(), d.run_bounds(),
                                                              out.data());
    check(cudaGetLastError(), "k_diagnostics");
    check(cudaStreamSynchronize(st), "diagnostics");
    std::vector<Diagnostics> runs;
    out.download(runs);
    const std::int64_t rebuilds = static_cast<std::int64_t>(d.control_words()[kRebuilds]);
    for (Diagnostics& r : runs) r.rebuilds = rebuilds;
    return runs;
}

}  // namespace silo::cuda
