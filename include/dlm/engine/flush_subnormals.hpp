// Float subnormals (|x| below 1.2e-38) cost an x86 core up to a hundred
// times a normal operation, and a point source's lattice response ahead of
// its wavefront is full of them: on the 2-core Xeon host a 96^3 uniform run
// spent 36 ms a step on them instead of 8 (perf/RESULTS.md, "Subnormals").
// flush_subnormals() sets flush-to-zero and denormals-are-zero on every host
// thread of Kokkos, which changes no value above 1e-38 (in metres); call it
// after Kokkos::initialize. Device threads are not touched.
#pragma once

#include <Kokkos_Core.hpp>

#if defined(__x86_64__) || defined(__SSE2__)
#include <xmmintrin.h>
#define DLM_HAVE_MXCSR 1
#endif

namespace dlm {

inline void flush_subnormals() {
#ifdef DLM_HAVE_MXCSR
  // FTZ is bit 15 of MXCSR, DAZ bit 6.
  _mm_setcsr(_mm_getcsr() | 0x8040);
  using Host = Kokkos::DefaultHostExecutionSpace;
  const int n = Host().concurrency();
  // A static schedule over as many items as threads: one item each.
  Kokkos::parallel_for("dlm::flush_subnormals",
                       Kokkos::RangePolicy<Host, Kokkos::Schedule<Kokkos::Static>>(0, n),
                       [](int) { _mm_setcsr(_mm_getcsr() | 0x8040); });
  Kokkos::fence();
#endif
}

// True when this thread flushes float subnormals to zero.
inline bool subnormals_flushed() {
#ifdef DLM_HAVE_MXCSR
  return (_mm_getcsr() & 0x8040) == 0x8040;
#else
  return false;
#endif
}

} // namespace dlm
