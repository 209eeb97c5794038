#include "engine/cuda/diagnostics.cuh"

#include "engine/core/diagnostics_sum.hpp"

namespace silo::cuda {
namespace {

constexpr int kDiagnosticsThreads = 256;

// One block per run, over that run's particles [bounds[k], bounds[k + 1]): strided per-thread
// sums, then a fixed tree.
__global__ void k_diagnostics(ParticleView particles, NeighborView lists, const RunParams* runs, const int* bounds,
                              Diagnostics* out) {
    // Raw storage: a __shared__ array cannot run Diagnostics' member initializers.
    __shared__ alignas(Diagnostics) unsigned char storage[kDiagnosticsThreads * sizeof(Diagnostics)];
    Diagnostics* sh = reinterpret_cast<Diagnostics*>(storage);
    Diagnostics diagnostics;
    for (int i = bounds[blockIdx.x] + threadIdx.x; i < bounds[blockIdx.x + 1]; i += blockDim.x) {
        int touching = 0;
        for (int k = 0; k < lists.count[i]; ++k) touching += lists.pair_overlap[slot_of(lists, i, k)] > 0.0;
        add_particle_diagnostics(diagnostics, particles, runs, i, touching);
    }
    sh[threadIdx.x] = diagnostics;
    __syncthreads();
    for (int stride = blockDim.x / 2; stride > 0; stride >>= 1) {
        if (threadIdx.x < stride) add_diagnostics(sh[threadIdx.x], sh[threadIdx.x + stride]);
        __syncthreads();
    }
    if (threadIdx.x == 0) out[blockIdx.x] = sh[0];
}

}  // namespace

std::vector<Diagnostics> run_diagnostics(const DeviceState& device, DeviceBuffer<Diagnostics>& out,
                                         cudaStream_t stream) {
    out.resize(device.nruns());
    k_diagnostics<<<device.nruns(), kDiagnosticsThreads, 0, stream>>>(device.particles(), device.lists(), device.runs(),
                                                                      device.run_bounds(), out.data());
    check(cudaGetLastError(), "k_diagnostics");
    check(cudaStreamSynchronize(stream), "diagnostics");
    std::vector<Diagnostics> runs;
    out.download(runs);
    const std::int64_t rebuilds = static_cast<std::int64_t>(device.control_words()[kRebuilds]);
    for (Diagnostics& r : runs) r.rebuilds = rebuilds;
    return runs;
}

}  // namespace silo::cuda
