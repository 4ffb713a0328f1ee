// Kernel launches, declared here and defined in engine/launch.tpp, so that
// the unrolled row kernels are compiled once per (Scalar, Space, medium) in
// their own translation unit. Host spaces take the row kernels
// (engine/spring_rows.hpp, engine/stencil_rows.hpp), devices one thread per
// site (engine/spring_gather.hpp, engine/stencil.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/coefficients.hpp"
#include "dlm/engine/spring_gather.hpp"
#include "dlm/engine/stencil.hpp"

#include <Kokkos_Core.hpp>

namespace dlm {

enum class Pass { Step, Accel };

template <class Scalar, class Space, class Coef> struct SpringLaunch {
  // ScaledCoef: the host row kernel's owner blocks (engine/owner_blocks.hpp);
  // empty otherwise.
  using Blocks = Kokkos::View<const Scalar *, typename Space::memory_space>;
  static void run(Pass pass, const SpringStep<Scalar, Space> &k, const Coef &coef,
                  const Blocks &blocks);
  // Energy of the springs summed through the gather's own entries.
  static double energy(const SpringStep<Scalar, Space> &k, const Coef &coef);
};

template <class Scalar, class Space> struct StencilLaunch {
  static void run(Pass pass, const StencilKernel<Scalar, Space> &k);
};

#define DLM_EXTERN_LAUNCH(T, S)                                                                    \
  extern template struct SpringLaunch<T, S, UniformCoef<T, S>>;                                    \
  extern template struct SpringLaunch<T, S, ScaledCoef<T, S>>;                                     \
  extern template struct SpringLaunch<T, S, IndexedCoef<T, S>>;                                    \
  extern template struct SpringLaunch<T, S, FullCoef<T, S>>;                                       \
  extern template struct StencilLaunch<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_LAUNCH)
#undef DLM_EXTERN_LAUNCH

} // namespace dlm
