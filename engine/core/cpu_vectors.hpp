// Which vector instructions the CPU backend's sphere contacts use (engine/cpu/lanes.hpp). Both
// give the same bits: AVX2 is used without FMA, and each lane takes the operations of one double.
#pragma once

namespace silo {

enum class CpuVectors {
    kBaseline,  // the build's x86-64 baseline (SSE)
    kAvx2,      // AVX2, where the CPU has it
};

// AVX2 where this CPU has it, else the baseline.
inline CpuVectors best_cpu_vectors() {
#if defined(__x86_64__) && defined(__GNUC__)
    return __builtin_cpu_supports("avx2") ? CpuVectors::kAvx2 : CpuVectors::kBaseline;
#else
    return CpuVectors::kBaseline;
#endif
}

inline const char* cpu_vectors_name(CpuVectors v) { return v == CpuVectors::kAvx2 ? "avx2" : "baseline"; }

}  // namespace silo
