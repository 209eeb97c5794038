// The neighbour-list rebuild on the device, as kernels that each return at once unless the device
// decided to rebuild (the control words): a graph can hold them unconditionally.
#pragma once

#include <cuda_runtime.h>

#include "engine/cuda/device_state.cuh"

namespace silo::cuda {

// Cell counts, a scan, the cell fill, the half lists (carrying the histories over), their copy
// and the reverse lists, on `stream`.
void launch_list_rebuild(const DeviceState& device, double limit2, double skin, cudaStream_t stream);

// Exclusive scan of `n` counts into starts[0..n] (starts[n]: the total), and into `cursor` if not
// null; only where a rebuild is due unless `always`.
void launch_exclusive_scan(Control control, double limit2, bool always, const int* counts, int* starts, int* cursor,
                           int n, cudaStream_t stream);

}  // namespace silo::cuda
