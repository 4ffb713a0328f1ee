// The (Scalar, execution space) pairs dlm compiles, one pair per scalar and
// enabled Kokkos backend. Each pair's engine and kernels are instantiated
// once, in translation units that CMakeLists.txt writes (one per pair and per
// medium representation, so that a build keeps every core busy); every other
// file sees the `extern template` declarations made with this list.
#pragma once

#include <Kokkos_Core.hpp>

#ifdef KOKKOS_ENABLE_SERIAL
#define DLM_BACKEND_SERIAL(X) X(float, Kokkos::Serial) X(double, Kokkos::Serial)
#else
#define DLM_BACKEND_SERIAL(X)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
#define DLM_BACKEND_OPENMP(X) X(float, Kokkos::OpenMP) X(double, Kokkos::OpenMP)
#else
#define DLM_BACKEND_OPENMP(X)
#endif
#ifdef KOKKOS_ENABLE_CUDA
#define DLM_BACKEND_CUDA(X) X(float, Kokkos::Cuda) X(double, Kokkos::Cuda)
#else
#define DLM_BACKEND_CUDA(X)
#endif

// X(Scalar, Space) for every pair.
#define DLM_FOR_EACH_BACKEND(X) DLM_BACKEND_SERIAL(X) DLM_BACKEND_OPENMP(X) DLM_BACKEND_CUDA(X)
