// The time step, written once for every kernel: the passes a kernel runs,
// the absorbing layers' damping, and the damped Verlet update
// u(t+dt) = 2u(t) - u(t-dt) + dt^2 f/m (paper eq. 32).
#pragma once

#include <Kokkos_Core.hpp>

namespace dlm {

// Kernel passes: the fused update, the acceleration alone (written out for
// the energy), and the energy of the springs each site owns (a reduction).
// Host row kernels take the Row tags: one work item per row of sites.
struct StepTag {};
struct AccelTag {};
struct EnergyTag {};
struct RowStepTag {};
struct RowAccelTag {};

template <class Scalar, class Mem> struct Fields {
  using View = Kokkos::View<Scalar *, Kokkos::LayoutRight, Mem>;
  using ConstView = Kokkos::View<const Scalar *, Kokkos::LayoutRight, Mem>;
};

// Absorbing layers: m u'' + m eta u' = f, central differences:
// u+ = (2u - (1 - g) u- + dt^2 f/m) / (1 + g), g = eta dt / 2 >= 0 (stable).
template <class Scalar, class Mem> struct Damping {
  typename Fields<Scalar, Mem>::ConstView g; // empty: no damping anywhere
  KOKKOS_INLINE_FUNCTION Scalar at(int s) const { return g.extent(0) ? g(s) : Scalar(0); }
};

// What a pass writes for one site with acceleration a = f/m: Step overwrites
// p = u(t-dt) with u(t+dt) (damping g, 0 outside the layers); the
// acceleration pass writes a into p.
template <bool Step, class Scalar>
KOKKOS_FORCEINLINE_FUNCTION void advance(Scalar &px, Scalar &py, Scalar &pz, Scalar ux, Scalar uy,
                                         Scalar uz, Scalar ax, Scalar ay, Scalar az, Scalar dt2,
                                         Scalar g) {
  if constexpr (Step) {
    const Scalar inv = Scalar(1) / (Scalar(1) + g);
    px = (Scalar(2) * ux - (Scalar(1) - g) * px + dt2 * ax) * inv;
    py = (Scalar(2) * uy - (Scalar(1) - g) * py + dt2 * ay) * inv;
    pz = (Scalar(2) * uz - (Scalar(1) - g) * pz + dt2 * az) * inv;
  } else {
    px = ax;
    py = ay;
    pz = az;
  }
}

} // namespace dlm
