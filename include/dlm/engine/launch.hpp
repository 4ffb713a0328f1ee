// Kernel launches, declared here, defined in engine/launch.tpp and
// instantiated with the engine of each (Scalar, Space). The one dispatch
// point between the kernel families (engine/kernel_family.hpp): the host row
// kernels (engine/spring_rows.hpp, whose unrolled tiles have their own units,
// and engine/stencil_rows.hpp) and the portable one-thread-per-site kernels
// (engine/spring_gather.hpp, engine/stencil.hpp), which every space can run.
// Kernels are templated on the memory space, launches on the execution space.
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/coefficients.hpp"
#include "dlm/engine/kernel_family.hpp"
#include "dlm/engine/spring_gather.hpp"
#include "dlm/engine/stencil.hpp"

#include <Kokkos_Core.hpp>

#include <stdexcept>
#include <string>

namespace dlm {

enum class Pass { Step, Accel };

template <class Space>
inline constexpr bool kHostSpace =
    Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename Space::memory_space>::accessible;

// The family a request runs on Space: auto is host on host spaces, portable
// elsewhere. Throws std::invalid_argument for host on a device.
template <class Space> KernelFamily resolve_kernel_family(KernelFamily f) {
  if (f == KernelFamily::Auto)
    return kHostSpace<Space> ? KernelFamily::Host : KernelFamily::Portable;
  if (f == KernelFamily::Host && !kHostSpace<Space>)
    throw std::invalid_argument(std::string("lattice.kernel: \"host\" on ") + Space::name() +
                                "; allowed there: \"auto\" or \"portable\" (the host row "
                                "kernels run on host execution spaces only: Serial, OpenMP)");
  return f;
}

// Rows (i, j) of the box, [i0, i1) x [j0, j1) (i1, j1 < 0: to the end):
// a decomposed run steps the rows that need no halo while the halo is in
// flight, then the frame around them.
struct RowWindow {
  int i0 = 0, i1 = -1, j0 = 0, j1 = -1;
  int i_end(const FccLayout &L) const { return i1 < 0 ? L.nx : i1; }
  int j_end(const FccLayout &L) const { return j1 < 0 ? L.ny : j1; }
  bool whole(const FccLayout &L) const {
    return i0 == 0 && j0 == 0 && i_end(L) == L.nx && j_end(L) == L.ny;
  }
};

// The interior sites (i, j, m), one thread each (m = 0 and nz/2 + 1 are halo
// slots), or those of the row slots [m_begin, m_end) and the rows of `w`;
// Tag, if given, picks the functor's pass.
template <class Space, class... Tag>
Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>, Tag...>
site_policy(const FccLayout &L, int m_begin = 1, int m_end = -1, const RowWindow &w = {}) {
  return Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>, Tag...>(
      {w.i0, w.j0, m_begin}, {w.i_end(L), w.j_end(L), m_end < 0 ? L.nz / 2 + 1 : m_end});
}

template <class Scalar, class Space, class Coef> struct SpringLaunch {
  using Mem = typename Space::memory_space;
  // ScaledCoef: the host row kernel's owner blocks (engine/owner_blocks.hpp);
  // empty otherwise.
  using Blocks = Kokkos::View<const Scalar *, Mem>;
  static void run(Pass pass, KernelFamily family, const SpringStep<Scalar, Mem> &k,
                  const Coef &coef, const Blocks &blocks, const RowWindow &w = {});
  // The row slots [1, m_end) alone, portable kernel on every space: the sites
  // a free surface cuts springs of, when the stencil takes the rest.
  static void surface(Pass pass, const SpringStep<Scalar, Mem> &k, const Coef &coef, int m_end,
                      const RowWindow &w = {});
  // Energy of the springs summed through the gather's own entries.
  static double energy(const SpringStep<Scalar, Mem> &k, const Coef &coef);
};

template <class Scalar, class Space> struct StencilLaunch {
  static void run(Pass pass, KernelFamily family,
                  const StencilKernel<Scalar, typename Space::memory_space> &k,
                  const RowWindow &w = {});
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
