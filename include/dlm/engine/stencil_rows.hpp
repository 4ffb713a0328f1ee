// The host row kernel of the uniform medium's stencil (engine/stencil.hpp):
// one row per work item; each site's force stays in registers over its 18
// neighbours (register blocking), and the loop over the row's sites is the
// vector loop. Host spaces only.
#pragma once

#include "dlm/engine/stencil.hpp"

namespace dlm {

template <class Scalar, class Mem> struct StencilRowKernel {
  StencilKernel<Scalar, Mem> k;

  void operator()(RowStepTag, int r) const {
    k.damping.g.extent(0) ? row<true, true>(r) : row<true, false>(r);
  }
  void operator()(RowAccelTag, int r) const { row<false, false>(r); }

  template <bool Step, bool Damped> void row(int r) const {
    const FccLayout &L = k.L;
    const int i = r / L.ny, j = r % L.ny, p = FccLayout::parity(i, j);
    const int M = L.nz / 2 + 1 - k.m_first, base = L.index(i, j, k.m_first);
    const Scalar *__restrict ux = k.ux.data() + base, *__restrict uy = k.uy.data() + base,
                             *__restrict uz = k.uz.data() + base;
    const Scalar *__restrict damp = Damped ? k.damping.g.data() + base : nullptr;
    Scalar *__restrict px = k.px.data() + base, *__restrict py = k.py.data() + base,
                       *__restrict pz = k.pz.data() + base;
    int off[kStencilCount];
    for (int n = 0; n < kStencilCount; ++n)
      off[n] = k.off[p][n];
    const Scalar dt2 = k.dt2;
#pragma omp simd
    for (int q = 0; q < M; ++q) {
      const Scalar x = ux[q], y = uy[q], z = uz[q];
      Scalar fx = 0, fy = 0, fz = 0;
#pragma GCC unroll 18
      for (int n = 0; n < kStencilCount; ++n) {
        const int o = off[n] + q;
        const Scalar dx = ux[o] - x, dy = uy[o] - y, dz = uz[o] - z;
        fx -= k.K[n][0] * dx + k.K[n][1] * dy + k.K[n][2] * dz;
        fy -= k.K[n][3] * dx + k.K[n][4] * dy + k.K[n][5] * dz;
        fz -= k.K[n][6] * dx + k.K[n][7] * dy + k.K[n][8] * dz;
      }
      advance<Step>(px[q], py[q], pz[q], x, y, z, fx, fy, fz, dt2, Damped ? damp[q] : Scalar(0));
    }
  }
};

} // namespace dlm
