// The uniform medium's operator: the homogeneous springs collapsed into 18
// fixed 3x3 blocks K_d / m, f/m = -sum_d K_d/m (u_d - u_0). One thread per
// site (the portable family); host spaces run engine/stencil_rows.hpp.
#pragma once

#include "dlm/engine/verlet.hpp"
#include "dlm/lattice/fcc_layout.hpp"

#include <Kokkos_Core.hpp>

namespace dlm {

template <class Scalar, class Mem> struct StencilKernel {
  using FV = typename Fields<Scalar, Mem>::View;
  using CV = typename Fields<Scalar, Mem>::ConstView;
  FccLayout L;
  CV ux, uy, uz;
  FV px, py, pz;
  Damping<Scalar, Mem> damping;
  Scalar dt2;
  Scalar K[kStencilCount][9];
  int off[2][kStencilCount];
  // First row slot m the stencil updates: 1, or below a free surface the
  // first whose springs the surface cuts none of (the slots above take the
  // spring gather: Engine::run_kernel).
  int m_first = 1;

  KOKKOS_INLINE_FUNCTION void accel(int t, int p, Scalar &ax, Scalar &ay, Scalar &az) const {
    const Scalar x0 = ux(t), y0 = uy(t), z0 = uz(t);
    Scalar fx = 0, fy = 0, fz = 0;
    for (int n = 0; n < kStencilCount; ++n) {
      const int s = t + off[p][n];
      const Scalar dx = ux(s) - x0, dy = uy(s) - y0, dz = uz(s) - z0;
      fx -= K[n][0] * dx + K[n][1] * dy + K[n][2] * dz;
      fy -= K[n][3] * dx + K[n][4] * dy + K[n][5] * dz;
      fz -= K[n][6] * dx + K[n][7] * dy + K[n][8] * dz;
    }
    ax = fx;
    ay = fy;
    az = fz;
  }
  template <bool Step> KOKKOS_INLINE_FUNCTION void site(int i, int j, int m) const {
    const int t = L.index(i, j, m), p = FccLayout::parity(i, j);
    Scalar ax, ay, az;
    accel(t, p, ax, ay, az);
    advance<Step>(px(t), py(t), pz(t), ux(t), uy(t), uz(t), ax, ay, az, dt2,
                  Step ? damping.at(t) : Scalar(0));
  }
  KOKKOS_INLINE_FUNCTION void operator()(StepTag, int i, int j, int m) const {
    site<true>(i, j, m);
  }
  KOKKOS_INLINE_FUNCTION void operator()(AccelTag, int i, int j, int m) const {
    site<false>(i, j, m);
  }
};

} // namespace dlm
