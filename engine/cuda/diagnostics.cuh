// The diagnostics of each run of the state, reduced on the device (diagnostics_sum.hpp).
#pragma once

#include <cuda_runtime.h>

#include <vector>

#include "engine/cuda/device_state.cuh"

namespace silo::cuda {

// Blocking: one entry per run, with the rebuild count of the control words (`out`: the device's
// results, kept between calls).
std::vector<Diagnostics> run_diagnostics(const DeviceState& device, DeviceBuffer<Diagnostics>& out,
                                         cudaStream_t stream);

}  // namespace silo::cuda
