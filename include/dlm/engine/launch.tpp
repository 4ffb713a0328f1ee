// Definitions of engine/launch.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS). The host row
// kernels' tiles stay out: engine/spring_rows.hpp declares them extern.
#pragma once

#include "dlm/engine/launch.hpp"
#include "dlm/engine/spring_rows.hpp"
#include "dlm/engine/stencil_rows.hpp"

#include <type_traits>

namespace dlm {

// A host row kernel over the rows of a window (row q of the window is row
// r = (i0 + q / width) * ny + j0 + q % width of the box).
template <class Rows, class Tag> struct WindowRows {
  Rows rows;
  int i0, j0, width, ny;
  void operator()(Tag t, int q) const { rows(t, (i0 + q / width) * ny + j0 + q % width); }
};

// Launches a host row kernel on the rows of w, in pass `pass`.
template <class Space, class Rows>
void launch_rows(const char *name, Pass pass, const Rows &rows, const FccLayout &L,
                 const RowWindow &w) {
  if (w.whole(L)) {
    if (pass == Pass::Step)
      Kokkos::parallel_for(name, Kokkos::RangePolicy<Space, RowStepTag>(0, L.nx * L.ny), rows);
    else
      Kokkos::parallel_for(name, Kokkos::RangePolicy<Space, RowAccelTag>(0, L.nx * L.ny), rows);
    return;
  }
  const int width = w.j_end(L) - w.j0, n = (w.i_end(L) - w.i0) * width;
  if (n <= 0)
    return;
  if (pass == Pass::Step)
    Kokkos::parallel_for(name, Kokkos::RangePolicy<Space, RowStepTag>(0, n),
                         WindowRows<Rows, RowStepTag>{rows, w.i0, w.j0, width, L.ny});
  else
    Kokkos::parallel_for(name, Kokkos::RangePolicy<Space, RowAccelTag>(0, n),
                         WindowRows<Rows, RowAccelTag>{rows, w.i0, w.j0, width, L.ny});
}

template <class Scalar, class Space, class Coef>
void SpringLaunch<Scalar, Space, Coef>::run(Pass pass, KernelFamily family,
                                            const SpringStep<Scalar, Mem> &k, const Coef &coef,
                                            const Blocks &blocks, const RowWindow &w) {
  const FccLayout &L = k.L;
  if constexpr (kHostSpace<Space>) {
    if (family == KernelFamily::Host) {
      launch_rows<Space>("dlm::spring_rows", pass,
                         SpringRowKernel<Scalar, Mem, Coef>{k, coef, blocks}, L, w);
      return;
    }
  }
  (void)family;
  (void)blocks;
  const SpringKernel<Scalar, Mem, Coef> sites{k, coef};
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::spring_sites", site_policy<Space, StepTag>(L, 1, -1, w), sites);
  else
    Kokkos::parallel_for("dlm::spring_sites", site_policy<Space, AccelTag>(L, 1, -1, w), sites);
}

template <class Scalar, class Space, class Coef>
void SpringLaunch<Scalar, Space, Coef>::surface(Pass pass, const SpringStep<Scalar, Mem> &k,
                                                const Coef &coef, int m_end, const RowWindow &w) {
  const SpringKernel<Scalar, Mem, Coef> sites{k, coef};
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::spring_surface", site_policy<Space, StepTag>(k.L, 1, m_end, w),
                         sites);
  else
    Kokkos::parallel_for("dlm::spring_surface", site_policy<Space, AccelTag>(k.L, 1, m_end, w),
                         sites);
}

template <class Scalar, class Space, class Coef>
double SpringLaunch<Scalar, Space, Coef>::energy(const SpringStep<Scalar, Mem> &k,
                                                 const Coef &coef) {
  double e = 0;
  Kokkos::parallel_reduce("dlm::spring_energy", site_policy<Space, EnergyTag>(k.L),
                          SpringKernel<Scalar, Mem, Coef>{k, coef}, e);
  return e;
}

template <class Scalar, class Space>
void StencilLaunch<Scalar, Space>::run(Pass pass, KernelFamily family,
                                       const StencilKernel<Scalar, typename Space::memory_space> &k,
                                       const RowWindow &w) {
  const FccLayout &L = k.L;
  if constexpr (kHostSpace<Space>) {
    if (family == KernelFamily::Host) {
      launch_rows<Space>("dlm::stencil_rows", pass,
                         StencilRowKernel<Scalar, typename Space::memory_space>{k}, L, w);
      return;
    }
  }
  (void)family;
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::stencil_sites", site_policy<Space, StepTag>(L, k.m_first, -1, w), k);
  else
    Kokkos::parallel_for("dlm::stencil_sites", site_policy<Space, AccelTag>(L, k.m_first, -1, w),
                         k);
}

} // namespace dlm
