// Kernel launches, declared here, defined in engine/launch.tpp and
// instantiated with the engine of each (Scalar, Space). Host spaces take the
// row kernels (engine/spring_rows.hpp, whose unrolled tiles have their own
// units, and engine/stencil_rows.hpp), devices one thread per site
// (engine/spring_gather.hpp, engine/stencil.hpp). Kernels are templated on
// the memory space, launches on the execution space.
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/coefficients.hpp"
#include "dlm/engine/spring_gather.hpp"
#include "dlm/engine/stencil.hpp"

#include <Kokkos_Core.hpp>

namespace dlm {

enum class Pass { Step, Accel };

// The interior sites (i, j, m), one thread each (m = 0 and nz/2 + 1 are halo
// slots); Tag, if given, picks the functor's pass.
template <class Space, class... Tag>
Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>, Tag...> site_policy(const FccLayout &L) {
  return Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>, Tag...>({0, 0, 1},
                                                               {L.nx, L.ny, L.nz / 2 + 1});
}

template <class Scalar, class Space, class Coef> struct SpringLaunch {
  using Mem = typename Space::memory_space;
  // ScaledCoef: the host row kernel's owner blocks (engine/owner_blocks.hpp);
  // empty otherwise.
  using Blocks = Kokkos::View<const Scalar *, Mem>;
  static void run(Pass pass, const SpringStep<Scalar, Mem> &k, const Coef &coef,
                  const Blocks &blocks);
  // Energy of the springs summed through the gather's own entries.
  static double energy(const SpringStep<Scalar, Mem> &k, const Coef &coef);
};

template <class Scalar, class Space> struct StencilLaunch {
  static void run(Pass pass, const StencilKernel<Scalar, typename Space::memory_space> &k);
};

#define DLM_EXTERN_LAUNCH(T, S)                                                                    \
  extern template struct SpringLaunch<T, S, UniformCoef<T, S::memory_space>>;                      \
  extern template struct SpringLaunch<T, S, ScaledCoef<T, S::memory_space>>;                       \
  extern template struct SpringLaunch<T, S, IndexedCoef<T, S::memory_space>>;                      \
  extern template struct SpringLaunch<T, S, FullCoef<T, S::memory_space>>;                         \
  extern template struct StencilLaunch<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_LAUNCH)
#undef DLM_EXTERN_LAUNCH

} // namespace dlm
