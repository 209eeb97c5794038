// The words through which the device decides the step loop on its own: the rebuild decision, the
// step and rebuild counters, the chunk's end. The host sets them at upload and reads the counters
// at download; no kernel in between needs the host.
#pragma once

#include <cstdint>

#include "engine/cuda/device_buffer.cuh"

namespace silo::cuda {

constexpr int kThreads = 128;

// The words, by their index in the one allocation. The squared displacements are double bits in
// an integer word: the bits of a non-negative double order like the double, so that an integer
// atomicMax takes their maximum.
enum ControlWord : int {
    kBeginDisplacement2 = 0,       // largest squared end displacement of the last begin outside
                                   // the persistent kernel
    kRebuildForced = 1,            // start, resume, capacity change, or asked by the persistent kernel
    kRebuilds = 2,                 // neighbour-list rebuilds done
    kStepsDone = 3,                // steps completed
    kPersistentDisplacement2 = 5,  // and 6: the persistent kernel's largest squared end
                                   // displacement of the begins of even and odd steps (double-
                                   // buffered: one is reset while the next begin fills the other)
    kChunkEndStep = 7,             // the step count at which the current chunk of steps ends
    kWorkHandedOut = 8,            // work-list entries handed out beyond the first round of the
                                   // current contact pass
};
// Word 4 is unused: the words after it keep the offsets the kernels were measured with.
constexpr int kControlWords = 9;

// What the kernels take: the words by name, and the list-overflow flag.
struct Control {
    unsigned long long* word;
    int* overflow;

    __device__ unsigned long long& begin_displacement2() const { return word[kBeginDisplacement2]; }
    __device__ unsigned long long& rebuild_forced() const { return word[kRebuildForced]; }
    __device__ unsigned long long& rebuilds() const { return word[kRebuilds]; }
    __device__ unsigned long long& steps_done() const { return word[kStepsDone]; }
    // parity: 0 for the begins of even steps, 1 for odd ones.
    __device__ unsigned long long& persistent_displacement2(std::int64_t parity) const {
        return word[kPersistentDisplacement2 + parity];
    }
    __device__ unsigned long long& chunk_end_step() const { return word[kChunkEndStep]; }
    __device__ unsigned long long& work_handed_out() const { return word[kWorkHandedOut]; }
};

inline int blocks_for(int n) { return (n + kThreads - 1) / kThreads; }

__device__ inline bool rebuild_needed(const Control control, double limit2) {
    return control.rebuild_forced() != 0ULL ||
           __longlong_as_double(static_cast<long long>(control.begin_displacement2())) > limit2;
}

// The warp's largest squared displacement (displacement2) into `word`: an integer atomicMax on the bits, exact
// and order-free.
__device__ inline void max_displacement_into(unsigned long long* word, double displacement2) {
    for (int off = 16; off > 0; off >>= 1)
        displacement2 = fmax(displacement2, __shfl_down_sync(0xffffffffu, displacement2, off));
    if ((threadIdx.x & 31) == 0 && displacement2 > 0.0)
        atomicMax(word, static_cast<unsigned long long>(__double_as_longlong(displacement2)));
}

// The step's bookkeeping, by one thread after the contact pass: every reader of the rebuild
// words (the rebuild kernels) ran before it, and the next writers (the next begin) run after it.
// The step counter counts steps whose forces are done; the next begin reads it.
__device__ inline void close_step_words(Control control, double limit2, bool step_done) {
    if (rebuild_needed(control, limit2)) control.rebuilds() += 1;
    control.begin_displacement2() = 0ULL;
    control.rebuild_forced() = 0ULL;
    if (step_done) control.steps_done() += 1;
}

}  // namespace silo::cuda
