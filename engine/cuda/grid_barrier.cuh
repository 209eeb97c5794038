// A grid-wide barrier for a cooperative kernel whose blocks arrive in two levels: the blocks of
// a group (blockIdx.x mod kBarrierGroups) on the group's counter, the last of each group on the
// root counter, and the last of those releases everyone by bumping a generation word that the
// waiting blocks poll. cooperative_groups' grid.sync() has every block add to one counter and
// poll that same word: the 528 arrivals of the persistent kernel (4 blocks per SM of an H100)
// queue on one address, behind the polls of the blocks already waiting. Here no counter sees
// more than ~33 arrivals and the polls go to a word of their own (its own 128-byte line).
// Same guarantee as grid.sync(): every write before the barrier, by any thread of the grid, is
// visible after it to every thread (release on arrival, acquire on the generation).
#pragma once

#include <cooperative_groups.h>
#include <cuda/atomic>

namespace silo::cuda {

constexpr int kBarrierGroups = 16;
constexpr int kBarrierLine = 32;  // unsigned ints per 128-byte line: one line per counter
// Words of a barrier: the group counters, the root counter, the generation; zeroed once.
constexpr int kBarrierWords = kBarrierLine * (kBarrierGroups + 2);

using DeviceAtomic = ::cuda::atomic_ref<unsigned int, ::cuda::thread_scope_device>;

struct GridBarrier {
    unsigned int* words = nullptr;  // kBarrierWords, all zero before the first kernel that uses it

    __device__ unsigned int* group_counter(unsigned int g) const { return words + kBarrierLine * g; }
    __device__ unsigned int* root_counter() const { return words + kBarrierLine * kBarrierGroups; }
    __device__ unsigned int* generation() const { return words + kBarrierLine * (kBarrierGroups + 1); }

    // The generation the grid is at, read by thread 0 of each block before its first arrival
    // (no barrier can complete before every block has arrived, so all read the same value).
    __device__ unsigned int current_generation() const {
        return DeviceAtomic(*generation()).load(::cuda::memory_order_acquire);
    }

    // All threads of every block call it; `gen` (thread 0's, from current_generation) advances.
    // Each last arriver resets its counter before it arrives one level up: nobody arrives at the
    // next barrier before the generation moves, which comes after that reset (release chain).
    __device__ void sync(unsigned int& gen) const {
        __syncthreads();
        if (threadIdx.x == 0) {
            const unsigned int blocks = gridDim.x;
            const unsigned int groups = blocks < kBarrierGroups ? blocks : kBarrierGroups;
            const unsigned int g = blockIdx.x % groups;
            const unsigned int in_group = blocks / groups + (g < blocks % groups ? 1u : 0u);
            DeviceAtomic group(*group_counter(g));
            if (group.fetch_add(1u, ::cuda::memory_order_acq_rel) == in_group - 1) {
                group.store(0u, ::cuda::memory_order_relaxed);
                DeviceAtomic root(*root_counter());
                if (root.fetch_add(1u, ::cuda::memory_order_acq_rel) == groups - 1) {
                    root.store(0u, ::cuda::memory_order_relaxed);
                    DeviceAtomic(*generation()).store(gen + 1u, ::cuda::memory_order_release);
                }
            }
            DeviceAtomic next(*generation());
            while (next.load(::cuda::memory_order_acquire) == gen) {
            }
            ++gen;
        }
        __syncthreads();
    }
};

// The barrier of a cooperative kernel: cooperative_groups' grid.sync(), or the two-level
// GridBarrier when one is given (SILO_CUDA_TREE_BARRIER=1; the same guarantee). A uniform branch.
class KernelBarrier {
public:
    __device__ explicit KernelBarrier(GridBarrier tree)
        : tree_(tree), generation_(tree.words && threadIdx.x == 0 ? tree.current_generation() : 0u) {}
    __device__ void sync() {
        if (tree_.words) {
            tree_.sync(generation_);
        } else {
            cooperative_groups::this_grid().sync();
        }
    }

private:
    GridBarrier tree_;
    unsigned int generation_;
};

}  // namespace silo::cuda
