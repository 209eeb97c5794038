// Host/device portability macro: every physics function is compiled for the CPU backend by the
// host compiler and for the CUDA backend by nvcc from this one source.
#pragma once

#if defined(__CUDACC__)
#define SILO_HD __host__ __device__ inline
#else
#define SILO_HD inline
#endif

// A per-particle function that the host compiler left out of line though its caller runs it for
// every particle-step (the call passed the particle's motion through the stack).
#if defined(__CUDACC__)
#define SILO_HD_INLINE __host__ __device__ __forceinline__
#else
#define SILO_HD_INLINE inline __attribute__((always_inline))
#endif

// A rarely taken and register-hungry path (the rim contact): a real call on the GPU, so that its
// registers are not reserved across the whole kernel that contains it (the contact pass spilled
// once the rim search grew). The host compiler decides for itself; the arithmetic is the same.
#if defined(__CUDACC__)
#define SILO_HD_COLD __host__ __device__ __noinline__ inline
#else
#define SILO_HD_COLD inline
#endif
