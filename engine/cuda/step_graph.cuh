// A chunk of steps as one CUDA graph: set the chunk's end, begin the first step, then a while
// node (CUDA 12.4+ conditional graphs) whose body runs the rebuild kernels (each returning at
// once unless a rebuild is due) and the persistent kernel, which clears the loop's condition when
// the chunk is done. The host launches the graph and waits for nothing until it needs a result.
#pragma once

#include <cuda_runtime.h>

#include <map>

#include "engine/cuda/device_state.cuh"

namespace silo::cuda {

// What a step needs besides the arrays.
struct StepSettings {
    double dt = 0.0;
    double limit2 = 0.0;  // rebuild_limit2 of the skin
    double skin = 0.0;
    double wall_margin = 0.0;  // wall_list_margin of the skin
    int device = 0;
};

// The rebuild kernels and the work list's, on `stream` (they return at once unless a rebuild is due).
void launch_rebuild(const DeviceState& device, const StepSettings& settings, cudaStream_t stream);

// The graphs of chunks of steps by length, captured at first use. They hold the device state's
// addresses: clear() after any reallocation (upload, list growth).
class StepGraphs {
public:
    StepGraphs(cudaStream_t stream, cudaStream_t side) : stream_(stream), side_(side) {}
    ~StepGraphs() { clear(); }
    StepGraphs(const StepGraphs&) = delete;
    StepGraphs& operator=(const StepGraphs&) = delete;

    cudaGraphExec_t of(int steps, const DeviceState& device, const StepSettings& settings);
    void clear();

private:
    cudaStream_t stream_, side_;  // side_ captures the while node's body
    std::map<int, cudaGraphExec_t> graphs_;
};

}  // namespace silo::cuda
