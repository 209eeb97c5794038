// The barrier between the steps of a stretch on several threads (cpu_backend.cpp's
// stretch_in_chunks): each thread waits for the others' bodies of the step before it begins the
// next. A counter and a generation on lines of their own, waited on by spinning and, after
// kSpinsBeforeYield rounds, by yielding the core (more threads than cores must still progress).
// With OpenMP's barrier, which also serves tasks and sleeping threads, two threads on 2000 spheres
// ran 2 % slower (docs/decisions/cpu-backend-speed.md).
#pragma once

#include <atomic>
#include <thread>

namespace silo {

class SpinBarrier {
public:
    // Every one of the `team` threads calls it; none returns before all have called it, and what
    // each wrote before it is seen by all after it.
    void wait(int team) {
        const unsigned generation = generation_.load(std::memory_order_acquire);
        if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
            arrived_.store(0, std::memory_order_relaxed);  // seen before the new generation
            generation_.store(generation + 1, std::memory_order_release);
            return;
        }
        for (long spins = 0; generation_.load(std::memory_order_acquire) == generation; ++spins) {
            if (spins < kSpinsBeforeYield) relax();
            else std::this_thread::yield();
        }
    }

private:
    // About a third of a millisecond of PAUSE on current x86 cores: far beyond a step's wait.
    static constexpr long kSpinsBeforeYield = 1L << 14;

    static void relax() {
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#elif defined(__aarch64__)
        asm volatile("yield");
#endif
    }

    alignas(64) std::atomic<int> arrived_{0};
    alignas(64) std::atomic<unsigned> generation_{0};
};

}  // namespace silo
