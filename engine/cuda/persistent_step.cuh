// The step kernels of the CUDA backend. A chunk of steps runs as: set the chunk's end, begin the
// first step, then the persistent kernel, which runs the steps between two neighbour-list
// rebuilds in one cooperative kernel (a contact pass over the work list, a grid barrier, a
// particle pass that finishes the step and begins the next, a grid barrier, and every thread
// reads the same rebuild decision) and leaves when a rebuild is due or the chunk is done. The
// graph (step_graph.cuh) loops over rebuild and persistent kernel.
#pragma once

#include <cuda_runtime.h>

#include "engine/cuda/device_state.cuh"

namespace silo::cuda {

// The first half of step steps_done + 1 for every particle, its largest displacement into
// begin_displacement2.
void launch_begin(const DeviceState& device, double dt, cudaStream_t stream);

// The forces of the current positions (contact pass and gather), with the closing half kick if
// `kick`; counts the step if `kick` (the start of a run evaluates without stepping).
void launch_forces(const DeviceState& device, double dt, double limit2, bool kick, cudaStream_t stream);

// The chunk ends `steps` steps after the current step count.
void launch_set_chunk_end(const DeviceState& device, long long steps, cudaStream_t stream);

// The persistent kernel; it sets `loop` to 0 when the chunk is done.
void launch_persistent(const DeviceState& device_state, double dt, double limit2, cudaGraphConditionalHandle loop,
                       int device, cudaStream_t stream);

// Whether the card runs cooperative kernels (all blocks resident, grid barriers).
bool supports_cooperative_launch(int device);

}  // namespace silo::cuda
