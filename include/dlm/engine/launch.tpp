// Definitions of engine/launch.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS). The host row
// kernels' tiles stay out: engine/spring_rows.hpp declares them extern.
#pragma once

#include "dlm/engine/launch.hpp"
#include "dlm/engine/spring_rows.hpp"
#include "dlm/engine/stencil_rows.hpp"

#include <type_traits>

namespace dlm {

template <class Scalar, class Space, class Coef>
void SpringLaunch<Scalar, Space, Coef>::run(Pass pass, KernelFamily family,
                                            const SpringStep<Scalar, Mem> &k, const Coef &coef,
                                            const Blocks &blocks) {
  const FccLayout &L = k.L;
  if constexpr (kHostSpace<Space>) {
    if (family == KernelFamily::Host) {
      const SpringRowKernel<Scalar, Mem, Coef> rows{k, coef, blocks};
      if (pass == Pass::Step)
        Kokkos::parallel_for("dlm::spring_rows",
                             Kokkos::RangePolicy<Space, RowStepTag>(0, L.nx * L.ny), rows);
      else
        Kokkos::parallel_for("dlm::spring_rows",
                             Kokkos::RangePolicy<Space, RowAccelTag>(0, L.nx * L.ny), rows);
      return;
    }
  }
  (void)family;
  (void)blocks;
  const SpringKernel<Scalar, Mem, Coef> sites{k, coef};
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::spring_sites", site_policy<Space, StepTag>(L), sites);
  else
    Kokkos::parallel_for("dlm::spring_sites", site_policy<Space, AccelTag>(L), sites);
}

template <class Scalar, class Space, class Coef>
void SpringLaunch<Scalar, Space, Coef>::surface(Pass pass, const SpringStep<Scalar, Mem> &k,
                                                const Coef &coef, int m_end) {
  const SpringKernel<Scalar, Mem, Coef> sites{k, coef};
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::spring_surface", site_policy<Space, StepTag>(k.L, 1, m_end), sites);
  else
    Kokkos::parallel_for("dlm::spring_surface", site_policy<Space, AccelTag>(k.L, 1, m_end), sites);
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
void StencilLaunch<Scalar, Space>::run(
    Pass pass, KernelFamily family, const StencilKernel<Scalar, typename Space::memory_space> &k) {
  const FccLayout &L = k.L;
  if constexpr (kHostSpace<Space>) {
    if (family == KernelFamily::Host) {
      const StencilRowKernel<Scalar, typename Space::memory_space> rows{k};
      if (pass == Pass::Step)
        Kokkos::parallel_for("dlm::stencil_rows",
                             Kokkos::RangePolicy<Space, RowStepTag>(0, L.nx * L.ny), rows);
      else
        Kokkos::parallel_for("dlm::stencil_rows",
                             Kokkos::RangePolicy<Space, RowAccelTag>(0, L.nx * L.ny), rows);
      return;
    }
  }
  (void)family;
  if (pass == Pass::Step)
    Kokkos::parallel_for("dlm::stencil_sites", site_policy<Space, StepTag>(L, k.m_first), k);
  else
    Kokkos::parallel_for("dlm::stencil_sites", site_policy<Space, AccelTag>(L, k.m_first), k);
}

} // namespace dlm
