// The words through which the device decides the step loop on its own: the rebuild decision, the
// step and rebuild counters, the chunk's end. The host sets them at upload and reads the counters
// at download; no kernel in between needs the host.
#pragma once

#include "engine/cuda/device_buffer.cuh"

namespace silo::cuda {

constexpr int kThreads = 128;

// word[0]: largest squared end displacement of the last begin outside the persistent kernel
//          (double bits; the bits of a non-negative double order like the double)
// word[1]: rebuild forced (start, resume, capacity change, or asked by the persistent kernel)
// word[2]: neighbour-list rebuilds done
// word[3]: steps completed
// word[4]: unused
// word[5], [6]: the persistent kernel's largest squared end displacement of the begins of even
//          and odd steps (double-buffered: one is reset while the next begin fills the other)
// word[7]: the step count at which the current chunk of steps ends
// word[8]: work-list entries handed out beyond the first round of the current contact pass
constexpr int kControlWords = 9;

struct Control {
    unsigned long long* word;
    int* overflow;
};

inline int blocks_for(int n) { return (n + kThreads - 1) / kThreads; }

__device__ inline bool rebuild_needed(const Control c, double limit2) {
    return c.word[1] != 0ULL || __longlong_as_double(static_cast<long long>(c.word[0])) > limit2;
}

// The warp's largest squared displacement d2 into `word`: an integer atomicMax on the bits, exact
// and order-free.
__device__ inline void max_displacement_into(unsigned long long* word, double d2) {
    for (int off = 16; off > 0; off >>= 1) d2 = fmax(d2, __shfl_down_sync(0xffffffffu, d2, off));
    if ((threadIdx.x & 31) == 0 && d2 > 0.0) atomicMax(word, static_cast<unsigned long long>(__double_as_longlong(d2)));
}

// The step's bookkeeping, by one thread after the contact pass: every reader of the rebuild
// words (the rebuild kernels) ran before it, and the next writers (the next begin) run after it.
// The step counter counts steps whose forces are done; the next begin reads it.
__device__ inline void close_step_words(Control c, double limit2, bool step_done) {
    if (rebuild_needed(c, limit2)) c.word[2] += 1;
    c.word[0] = 0ULL;
    c.word[1] = 0ULL;
    if (step_done) c.word[3] += 1;
}

}  // namespace silo::cuda
