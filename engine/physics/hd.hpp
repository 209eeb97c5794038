// Host/device portability macro: every physics function is compiled for the CPU backend by the
// host compiler and for the CUDA backend by nvcc from this one source.
#pragma once

#if defined(__CUDACC__)
#define SILO_HD __host__ __device__ inline
#else
#define SILO_HD inline
#endif
