// Functions that host setup and device kernels both call, without making a
// header depend on Kokkos: what KOKKOS_INLINE_FUNCTION expands to under nvcc.
#pragma once

#if defined(__CUDACC__)
#define DLM_HOST_DEVICE __host__ __device__ inline
#else
#define DLM_HOST_DEVICE inline
#endif
