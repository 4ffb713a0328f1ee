// The octahedral PML's two passes (engine/octahedral_pml.hpp): included once
// per (Scalar, Space) by the generated instantiation units.
#pragma once

#include "dlm/engine/device_copy.hpp"
#include "dlm/engine/octahedral_pml.hpp"

#include <stdexcept>
#include <string>

namespace dlm {

namespace octahedral {
// Full unrolling of the points' short loops, so that the host rows' loop
// over slots is the one vector loop.
#if defined(__CUDA_ARCH__)
#define DLM_UNROLL _Pragma("unroll")
#elif defined(__GNUC__) && !defined(__clang__)
#define DLM_UNROLL _Pragma("GCC unroll 18")
#else
#define DLM_UNROLL
#endif
// The host rows' vector loop: GCC vectorises it under ivdep, not under
// omp simd (with -fopenmp the points stay calls there).
#if defined(__GNUC__) && !defined(__clang__) && !defined(__CUDACC__)
#define DLM_ROW_LOOP _Pragma("GCC ivdep")
#else
#define DLM_ROW_LOOP _Pragma("omp simd")
#endif

// One damped axis at one point: the difference d (3 components) takes 1/s,
// the split second difference r takes 1/s^2 (two cascaded recursions).
// Memory m (stride apart): psi of d, then the two cascades of r.
template <class Scalar>
KOKKOS_FORCEINLINE_FUNCTION void stretch_axis(Scalar *m, long stride, Scalar b, Scalar c,
                                              Scalar d[3], Scalar r[3]) {
  DLM_UNROLL
  for (int k = 0; k < 3; ++k) {
    Scalar &p0 = m[k * stride], &p1 = m[(3 + k) * stride], &p2 = m[(6 + k) * stride];
    p0 = b * p0 + c * d[k];
    d[k] += p0;
    p1 = b * p1 + c * r[k];
    const Scalar r1 = r[k] + p1;
    p2 = b * p2 + c * r1;
    r[k] = r1 + p2;
  }
}

// Axis `axis` of octahedral_neighbours()[t] (lattice/octahedral_form.hpp):
// 6 faces -x, +x, -y, +y, -z, +z, then 8 corners, x fastest (local arrays:
// device code reads them).
KOKKOS_INLINE_FUNCTION constexpr int near(int t, int axis) {
  constexpr int o[3][kOctahedralNear] = {{-1, 1, 0, 0, 0, 0, -1, 1, -1, 1, -1, 1, -1, 1},
                                         {0, 0, -1, 1, 0, 0, -1, -1, 1, 1, -1, -1, 1, 1},
                                         {0, 0, 0, 0, -1, 1, -1, -1, -1, -1, 1, 1, 1, 1}};
  return o[axis][t];
}

// Where axis a's stretch (b, c) sits in bc at a point: per coordinate of
// axis a (separable), or in the box's multi-axial table (MP).
template <bool MP>
KOKKOS_FORCEINLINE_FUNCTION int stretch_entry(const OctahedralBox &b, int bc_stride, int a,
                                              const int coord[3]) {
  if constexpr (MP)
    return int(b.mt) + 2 * (a * b.mcount + (coord[0] - b.mlo[0]) * b.mst[0] +
                            (coord[1] - b.mlo[1]) * b.mst[1] + (coord[2] - b.mlo[2]) * b.mst[2]);
  else
    return 2 * (a * bc_stride + coord[a] + 2);
}

// The memory slot of axis a among the box's damped axes D.
KOKKOS_INLINE_FUNCTION constexpr int slot_of(int D, int a) {
  return (a > 0 && (D & 1) ? 1 : 0) + (a > 1 && (D & 2) ? 1 : 0);
}
} // namespace octahedral

// What a hole writes (engine/octahedral_pml.hpp): the stretch's change of
// W and Z, dW_a = sum_b G_ab (D~_b - D_b) u and dZ_a (9 each), and on each
// damped axis a the whole W~_a and Z~_a (3 each), which the sites' outer
// stretch takes. Where the memory is zero the change is zero, to the bit.
template <class Scalar, class Mem>
template <int DO>
DLM_OCTAHEDRAL_POINT void
OctahedralPasses<Scalar, Mem>::hole_point(const OctahedralBox &b, const Scalar *x, const Scalar *y,
                                          const Scalar *z, int r0, const int *off, int h, Scalar *w,
                                          long n, int i, int j, int k) const {
  constexpr int D = DO & 7;           // the damped axes
  constexpr bool O = (DO & 8) != 0;   // the orthotropic coefficients only
  constexpr bool MP = (DO & 16) != 0; // multi-axial: the box's table
  Scalar s[kOctahedralNear][3];
  DLM_UNROLL
  for (int t = 0; t < kOctahedralNear; ++t) {
    const int q = r0 + off[t];
    s[t][0] = x[q];
    s[t][1] = y[q];
    s[t][2] = z[q];
  }
  Scalar g[3][3], rho[3][3], dg[3][3], drho[3][3]; // [axis][component]
  DLM_UNROLL
  for (int k = 0; k < 3; ++k) {
    Scalar face = 0, corner = 0;
    DLM_UNROLL
    for (int t = 0; t < 6; ++t)
      face += s[t][k];
    DLM_UNROLL
    for (int t = 6; t < kOctahedralNear; ++t)
      corner += s[t][k];
    const Scalar est = Scalar(0.25) * face - Scalar(0.0625) * corner;
    DLM_UNROLL
    for (int a = 0; a < 3; ++a) {
      g[a][k] = Scalar(0.5) * (s[2 * a + 1][k] - s[2 * a][k]);
      rho[a][k] = Scalar(0.5) * (s[2 * a + 1][k] + s[2 * a][k]) - est;
    }
  }
  const int coord[3] = {i, j, k};
  DLM_UNROLL
  for (int a = 0; a < 3; ++a) {
    DLM_UNROLL
    for (int k = 0; k < 3; ++k)
      dg[a][k] = drho[a][k] = 0;
    if (D & (1 << a)) {
      Scalar g0[3] = {g[a][0], g[a][1], g[a][2]}, r0v[3] = {rho[a][0], rho[a][1], rho[a][2]};
      const int e = octahedral::stretch_entry<MP>(b, bc_stride, a, coord);
      Scalar *mem = hole_psi.data() + b.hole_mem + 9 * octahedral::slot_of(D, a) * b.n_hole + h;
      octahedral::stretch_axis(mem, b.n_hole, bc(e), bc(e + 1), g[a], rho[a]);
      DLM_UNROLL
      for (int k = 0; k < 3; ++k) {
        dg[a][k] = g[a][k] - g0[k];
        drho[a][k] = rho[a][k] - r0v[k];
      }
    }
  }
  constexpr int pa[3] = {0, 0, 1}, pb[3] = {1, 2, 2};
  DLM_UNROLL
  for (int a = 0; a < 3; ++a)
    DLM_UNROLL
  for (int r = 0; r < 3; ++r) {
    Scalar dW = 0, W = 0;
    DLM_UNROLL
    for (int bb = 0; bb < 3; ++bb)
      DLM_UNROLL
    for (int k = 0; k < 3; ++k) {
      if (!octahedral::g_used(O, a, bb, r, k))
        continue;
      const Scalar Gv = G[(3 * a + bb) * 9 + 3 * r + k];
      if (D & (1 << bb))
        dW += Gv * dg[bb][k];
      if (D & (1 << a))
        W += Gv * g[bb][k];
    }
    w[(3 * a + r) * n] = dW;
    if (D & (1 << a))
      w[(18 + 6 * octahedral::slot_of(D, a) + r) * n] = W;
  }
  // Per pair (x, y), (x, z), (y, z): B (rho~_a - rho~_b) and its change.
  Scalar v[3][3], dv[3][3];
  DLM_UNROLL
  for (int q = 0; q < 3; ++q)
    DLM_UNROLL
  for (int r = 0; r < 3; ++r) {
    Scalar acc = 0, dacc = 0;
    const bool on = (D & (1 << pa[q])) || (D & (1 << pb[q]));
    DLM_UNROLL
    for (int k = 0; k < 3; ++k) {
      const Scalar Bv = B[9 * q + 3 * r + k];
      if (on && octahedral::b_used(O, r, k)) {
        acc += Bv * (rho[pa[q]][k] - rho[pb[q]][k]);
        dacc += Bv * (drho[pa[q]][k] - drho[pb[q]][k]);
      }
    }
    v[q][r] = acc;
    dv[q][r] = dacc;
  }
  DLM_UNROLL
  for (int r = 0; r < 3; ++r) {
    w[(9 + r) * n] = dv[0][r] + dv[1][r];
    w[(12 + r) * n] = dv[2][r] - dv[0][r];
    w[(15 + r) * n] = -dv[1][r] - dv[2][r];
    if (D & 1)
      w[(18 + 6 * octahedral::slot_of(D, 0) + 3 + r) * n] = v[0][r] + v[1][r];
    if (D & 2)
      w[(18 + 6 * octahedral::slot_of(D, 1) + 3 + r) * n] = v[2][r] - v[0][r];
    if (D & 4)
      w[(18 + 6 * octahedral::slot_of(D, 2) + 3 + r) * n] = -v[1][r] - v[2][r];
  }
}

// A site's correction f~ - f from its 14 holes: D_a^T dW_a and rho_a^T dZ_a
// on every axis (sum_a u_est^T dZ_a = 0: sum_a dZ_a = 0), and on each
// damped axis a the outer stretch of the whole D_a^T W~_a and
// rho_a^T Z~_a, less the whole.
template <class Scalar, class Mem>
template <int D>
DLM_OCTAHEDRAL_POINT void OctahedralPasses<Scalar, Mem>::site_point(const OctahedralBox &b, int s0,
                                                                    int ls, const Scalar *w, long n,
                                                                    int h0, int i, int j, int k,
                                                                    const HoleDeltas &hd) const {
  int hn[kOctahedralNear];
  DLM_UNROLL
  for (int t = 0; t < kOctahedralNear; ++t)
    hn[t] = h0 + hd.d[t];
  const int coord[3] = {i, j, k};
  Scalar d[3] = {0, 0, 0};
  DLM_UNROLL
  for (int a = 0; a < 3; ++a) {
    Scalar hw[3], tw[3];
    DLM_UNROLL
    for (int r = 0; r < 3; ++r) {
      const Scalar *dW = w + (3 * a + r) * n, *dZ = w + (9 + 3 * a + r) * n;
      d[r] -= Scalar(0.5) * (dW[hn[2 * a]] - dW[hn[2 * a + 1]]) +
              Scalar(2) * Scalar(0.5) * (dZ[hn[2 * a]] + dZ[hn[2 * a + 1]]);
      if (D & (1 << a)) {
        const Scalar *W = w + (18 + 6 * octahedral::slot_of(D, a) + r) * n,
                     *Z = w + (18 + 6 * octahedral::slot_of(D, a) + 3 + r) * n;
        Scalar face = 0, corner = 0;
        DLM_UNROLL
        for (int q = 0; q < 6; ++q)
          face += Z[hn[q]];
        DLM_UNROLL
        for (int q = 6; q < kOctahedralNear; ++q)
          corner += Z[hn[q]];
        hw[r] = Scalar(0.5) * (W[hn[2 * a]] - W[hn[2 * a + 1]]);
        tw[r] = Scalar(0.5) * (Z[hn[2 * a]] + Z[hn[2 * a + 1]]) - Scalar(0.25) * face +
                Scalar(0.0625) * corner;
      }
    }
    if (D & (1 << a)) {
      Scalar hs[3] = {hw[0], hw[1], hw[2]}, ts[3] = {tw[0], tw[1], tw[2]};
      const int e = octahedral::stretch_entry<(D & 16) != 0>(b, bc_stride, a, coord);
      Scalar *mem = site_psi.data() + b.site_mem + 9 * octahedral::slot_of(D, a) * b.n_site + ls;
      octahedral::stretch_axis(mem, b.n_site, bc(e), bc(e + 1), hs, ts);
      DLM_UNROLL
      for (int r = 0; r < 3; ++r)
        d[r] -= (hs[r] - hw[r]) + Scalar(2) * (ts[r] - tw[r]);
    }
  }
  px.data()[s0] += dt2 * d[0];
  py.data()[s0] += dt2 * d[1];
  pz.data()[s0] += dt2 * d[2];
}

template <class Scalar, class Mem>
template <bool Ring>
KOKKOS_INLINE_FUNCTION HoleDeltas OctahedralPasses<Scalar, Mem>::hole_deltas(const OctahedralBox &b,
                                                                             int i, int j, int m,
                                                                             int p) {
  using octahedral::near;
  auto at = [&b](int i, int j, int m) {
    return Ring ? b.ring_local(i, j, m) : b.hole_local(i, j, m);
  };
  const int h0 = at(i, j, m);
  HoleDeltas hd;
  for (int t = 0; t < kOctahedralNear; ++t) // the hole q = x + o sits at q - e_z
    hd.d[t] = at(i + near(t, 0), j + near(t, 1), m + (p + near(t, 2) + 1) / 2 - 1) - h0;
  return hd;
}

// A row runs along z (slots m), a line along y (every second j, one parity).
template <class Scalar, class Mem>
template <int DO>
void OctahedralPasses<Scalar, Mem>::hole_row(const OctahedralBox &b, int i, int j, int p) const {
  const int lo = b.mh[p][0], hi = b.mh[p][1];
  const int r0 = L.index(i, j, lo) - lo, h0 = b.hole_local(i, j, lo) - lo;
  Scalar *w = ring.data() + b.ring + b.ring_local(i, j, lo) - lo;
  const long n = 4L * b.ring_plane;
  DLM_ROW_LOOP
  for (int m = lo; m <= hi; ++m)
    hole_point<DO>(b, ux.data(), uy.data(), uz.data(), r0 + m, hole_off[p], h0 + m, w + m, n, i, j,
                   2 * m - 1 + p);
}

template <class Scalar, class Mem>
template <int D>
void OctahedralPasses<Scalar, Mem>::site_row(const OctahedralBox &b, int i, int j, int p) const {
  const int lo = b.ms[p][0], hi = b.ms[p][1];
  const HoleDeltas hd = hole_deltas<true>(b, i, j, lo, p);
  const int s0 = L.index(i, j, lo) - lo, l0 = b.site_local(i, j, lo) - lo,
            h0 = b.ring_local(i, j, lo) - lo;
  const Scalar *w = ring.data() + b.ring;
  const long n = 4L * b.ring_plane;
  DLM_ROW_LOOP
  for (int m = lo; m <= hi; ++m)
    site_point<D>(b, s0 + m, l0 + m, w, n, h0 + m, i, j, 2 * (m - 1) + p, hd);
}

template <class Scalar, class Mem>
template <int DO>
void OctahedralPasses<Scalar, Mem>::hole_line(const OctahedralBox &b, int c, int m, int p) const {
  // The line in plane c: along j (b.stream 0, c = i) or along i (1, c = j).
  int i = c, j = b.j0 - 1 + (FccLayout::parity(c, b.j0 - 1) != p), n = (b.j1 + 1 - j) / 2 + 1;
  if (b.stream) {
    j = c;
    i = b.i0 - 1 + (FccLayout::parity(b.i0 - 1, c) != p);
    n = (b.i1 + 1 - i) / 2 + 1;
  }
  const int si = b.stream ? 2 : 0, sj = 2 - si;
  // The hole q sits at q - e_z = (i, j, m); its sites are q + o, moved by
  // o + e_z from (i, j, m).
  using octahedral::near;
  const int r0 = b.slab_local(i, j, m), h = b.hole_local(i, j, m), k = 2 * (m - 1) + p + 1;
  HoleDeltas off;
  for (int t = 0; t < kOctahedralNear; ++t)
    off.d[t] = b.slab_local(i + near(t, 0), j + near(t, 1), m + (near(t, 2) + 1 + p) / 2) - r0;
  const Scalar *x = slab.data() + b.slab, *y = x + b.n_slab, *z = y + b.n_slab;
  Scalar *w = ring.data() + b.ring + b.ring_local(i, j, m);
  const long nw = 4L * b.ring_plane;
  DLM_ROW_LOOP
  for (int t = 0; t < n; ++t)
    hole_point<DO>(b, x, y, z, r0 + t, off.d, h + t, w + t, nw, i + si * t, j + sj * t, k);
}

template <class Scalar, class Mem>
template <int D>
void OctahedralPasses<Scalar, Mem>::site_line(const OctahedralBox &b, int c, int m, int p) const {
  int i = c, j = b.j0 + (FccLayout::parity(c, b.j0) != p), n = (b.j1 - j) / 2 + 1;
  if (b.stream) {
    j = c;
    i = b.i0 + (FccLayout::parity(b.i0, c) != p);
    n = (b.i1 - i) / 2 + 1;
  }
  if (n <= 0)
    return;
  const int si = b.stream ? 2 : 0, sj = 2 - si;
  const HoleDeltas hd = hole_deltas<true>(b, i, j, m, p);
  const int s0 = L.index(i, j, m), step = L.index(si, sj, 0) - L.index(0, 0, 0),
            ls = b.site_local(i, j, m), h0 = b.ring_local(i, j, m), k = 2 * (m - 1) + p;
  const Scalar *w = ring.data() + b.ring;
  const long nw = 4L * b.ring_plane;
  DLM_ROW_LOOP
  for (int t = 0; t < n; ++t)
    site_point<D>(b, s0 + t * step, ls + t, w, nw, h0 + t, i + si * t, j + sj * t, k, hd);
}

// Calls CALL(D) for the box's mask D (1-7, or 23: 7 + 16, multi-axial); the
// holes' pass also for D + 8 (9-15 and 31: the orthotropic coefficients only,
// OctahedralPasses::ortho).
#define DLM_OCTAHEDRAL_CASE(V, CALL)                                                               \
  case V:                                                                                          \
    CALL(V);                                                                                       \
    break;
#define DLM_OCTAHEDRAL_DISPATCH(MASK, CALL)                                                        \
  switch (MASK) {                                                                                  \
    DLM_OCTAHEDRAL_CASE(1, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(2, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(3, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(4, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(5, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(6, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(23, CALL)                                                                  \
  default:                                                                                         \
    CALL(7);                                                                                       \
    break;                                                                                         \
  }
#define DLM_OCTAHEDRAL_DISPATCH_HOLES(MASK, CALL)                                                  \
  switch (MASK) {                                                                                  \
    DLM_OCTAHEDRAL_CASE(1, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(2, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(3, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(4, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(5, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(6, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(7, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(9, CALL)                                                                   \
    DLM_OCTAHEDRAL_CASE(10, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(11, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(12, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(13, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(14, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(23, CALL)                                                                  \
    DLM_OCTAHEDRAL_CASE(31, CALL)                                                                  \
  default:                                                                                         \
    CALL(15);                                                                                      \
    break;                                                                                         \
  }

template <class Scalar, class Mem>
KOKKOS_INLINE_FUNCTION void OctahedralPasses<Scalar, Mem>::operator()(HolePointTag, int r,
                                                                      int mm) const {
  const OctahedralBox &b = boxes(hole_rows(3 * r));
  const int i = hole_rows(3 * r + 1), j = hole_rows(3 * r + 2), p = FccLayout::parity(i, j);
  const int m = b.mh[p][0] + mm;
  if (m > b.mh[p][1])
    return;
  const int h = b.hole_local(i, j, m);
#define DLM_CALL(D)                                                                                \
  hole_point<D>(b, ux.data(), uy.data(), uz.data(), L.index(i, j, m), hole_off[p], h,              \
                wz.data() + b.wz + h, b.n_hole, i, j, 2 * m - 1 + p)
  DLM_OCTAHEDRAL_DISPATCH_HOLES(b.mask | ortho | b.multi, DLM_CALL)
#undef DLM_CALL
}

template <class Scalar, class Mem>
KOKKOS_INLINE_FUNCTION void OctahedralPasses<Scalar, Mem>::operator()(SitePointTag, int r,
                                                                      int mm) const {
  const int id = site_rows(3 * r);
  const OctahedralBox &b = boxes(id);
  const int i = site_rows(3 * r + 1), j = site_rows(3 * r + 2), p = FccLayout::parity(i, j);
  const int m = b.ms[p][0] + mm;
  if (m > b.ms[p][1])
    return;
  const HoleDeltas &hd = site_deltas(4 * id + 2 * p + ((b.stream ? i - b.i0 : j - b.j0) & 1));
#define DLM_CALL(D)                                                                                \
  site_point<D>(b, L.index(i, j, m), b.site_local(i, j, m), wz.data() + b.wz, b.n_hole,            \
                b.hole_local(i, j, m), i, j, 2 * (m - 1) + p, hd)
  DLM_OCTAHEDRAL_DISPATCH(b.mask | b.multi, DLM_CALL)
#undef DLM_CALL
}

// A line of a box's slab (one j parity), copied from u.
template <class Scalar, class Mem>
void OctahedralPasses<Scalar, Mem>::slab_line(const OctahedralBox &b, int c, int m,
                                              int half) const {
  const int i = b.stream ? b.i0 - 2 + half : c, j = b.stream ? c : b.j0 - 2 + half,
            n = ((b.stream ? b.sI : b.sJ) - half + 1) / 2,
            step = L.index(b.stream ? 2 : 0, b.stream ? 0 : 2, 0) - L.index(0, 0, 0);
  const int s0 = L.index(i, j, m), d0 = b.slab_local(i, j, m);
  Scalar *x = slab.data() + b.slab, *y = x + b.n_slab, *z = y + b.n_slab;
  const Scalar *ax = ux.data(), *ay = uy.data(), *az = uz.data();
  DLM_ROW_LOOP
  for (int t = 0; t < n; ++t) {
    x[d0 + t] = ax[s0 + t * step];
    y[d0 + t] = ay[s0 + t * step];
    z[d0 + t] = az[s0 + t * step];
  }
}

// One box, plane by plane (host family): the holes of plane c, then the
// sites of plane c - 1, whose holes (planes c - 2 .. c) are then all in the
// ring of 4 planes; the holes of plane c + 1 overwrite plane c - 3, which no
// site still reads. A box run by lines first copies its slab's plane c + 1
// (also a ring of 4 planes) from u. DO: the damped axes, + 8 for the
// orthotropic coefficients only (the holes').
template <class Scalar, class Mem>
template <int DO, class Team>
void OctahedralPasses<Scalar, Mem>::stream_box(const Team &team, const OctahedralBox &b) const {
  constexpr int D = DO & ~8; // the sites' passes: the damped axes and the multi-axial bit
  constexpr bool lines = OctahedralBox::by_lines(D);
  const int c0 = (b.stream ? b.j0 : b.i0) - 1, c1 = (b.stream ? b.j1 : b.i1) + 1;
  // Calls f(x, y, p) for each line (x = c, y = m) or row (x, y = i, j) of
  // plane c: the holes' (halo 1, slots mh) or the sites' (halo 0, slots ms).
  auto each = [&](int c, int halo, const int(&slots)[2][2], auto &&f) {
    if constexpr (lines) {
      const int n0 = slots[0][1] - slots[0][0] + 1, n = n0 + slots[1][1] - slots[1][0] + 1;
      Kokkos::parallel_for(Kokkos::TeamThreadRange(team, n), [&](int r) {
        const int p = r >= n0;
        f(c, slots[p][0] + r - p * n0, p);
      });
    } else {
      const int lo = (b.stream ? b.i0 : b.j0) - halo,
                n = (b.stream ? b.i1 - b.i0 : b.j1 - b.j0) + 1 + 2 * halo;
      Kokkos::parallel_for(Kokkos::TeamThreadRange(team, n), [&](int r) {
        const int i = b.stream ? lo + r : c, j = b.stream ? c : lo + r;
        f(i, j, FccLayout::parity(i, j));
      });
    }
  };
  auto copy_slab = [&](int c) {
    Kokkos::parallel_for(Kokkos::TeamThreadRange(team, 2 * (b.hm + 1)),
                         [&](int r) { slab_line(b, c, b.hm0 + r / 2, r % 2); });
  };
  if constexpr (lines) {
    copy_slab(c0 - 1);
    copy_slab(c0);
  }
  for (int c = c0; c <= c1; ++c) {
    if constexpr (lines) {
      copy_slab(c + 1);
      team.team_barrier();
    }
    each(c, 1, b.mh, [&](int x, int y, int p) {
      if constexpr (lines)
        hole_line<DO>(b, x, y, p);
      else
        hole_row<DO>(b, x, y, p);
    });
    team.team_barrier();
    if (c < c0 + 2)
      continue;
    each(c - 1, 0, b.ms, [&](int x, int y, int p) {
      if constexpr (lines)
        site_line<D>(b, x, y, p);
      else
        site_row<D>(b, x, y, p);
    });
  }
}

template <class Scalar, class Mem>
template <class Team>
void OctahedralPasses<Scalar, Mem>::operator()(BoxStreamTag, const Team &team) const {
  const OctahedralBox &b = boxes(host_order(team.league_rank()));
#define DLM_CALL(DO) stream_box<DO>(team, b)
  DLM_OCTAHEDRAL_DISPATCH_HOLES(b.mask | ortho | b.multi, DLM_CALL)
#undef DLM_CALL
}
#undef DLM_OCTAHEDRAL_DISPATCH
#undef DLM_OCTAHEDRAL_DISPATCH_HOLES
#undef DLM_OCTAHEDRAL_CASE

template <class Scalar, class Space>
OctahedralPml<Scalar, Space>::OctahedralPml(const OctahedralPmlTables<Scalar> &t,
                                            KernelFamily family, int threads_per_box)
    : family_(family) {
  if (!Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible)
    family_ = KernelFamily::Portable;
  k_.L = t.L;
  k_.boxes = detail::to_device<Kokkos::View<OctahedralBox *, Mem>>("dlm::opml::boxes", t.boxes);
  if (family_ == KernelFamily::Host) {
    k_.host_order =
        detail::to_device<Kokkos::View<int *, Mem>>("dlm::opml::host_order", t.host_order);
    k_.slab = Kokkos::View<Scalar *, Mem>("dlm::opml::slab", std::size_t(t.slab));
    k_.ring = Kokkos::View<Scalar *, Mem>("dlm::opml::ring", std::size_t(t.ring));
    // A team per box; more threads than big boxes (6 faces) share a box.
    team_size_ = threads_per_box > 0 ? threads_per_box : std::max(1, Space().concurrency() / 6);
    if constexpr (Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible)
      team_size_ = std::min(
          team_size_, std::max(1, BoxPolicy(1, 1).team_size_max(k_, Kokkos::ParallelForTag())));
  } else {
    k_.hole_rows = detail::to_device<Kokkos::View<int *, Mem>>("dlm::opml::hole_rows", t.hole_rows);
    k_.site_rows = detail::to_device<Kokkos::View<int *, Mem>>("dlm::opml::site_rows", t.site_rows);
    k_.wz = Kokkos::View<Scalar *, Mem>("dlm::opml::wz", std::size_t(t.wz));
    // The holes' offsets about a site depend on the box, the row parity and,
    // in a box by lines, the parity along its lines: 4 per box, once here.
    std::vector<HoleDeltas> deltas;
    for (const OctahedralBox &b : t.boxes)
      for (int p = 0; p < 2; ++p)
        for (int q = 0; q < 2; ++q) {
          const int i = b.stream ? b.i0 + q : b.i0 + ((p + b.i0 + b.j0 + q) & 1),
                    j = b.stream ? b.j0 + ((p + b.i0 + b.j0 + q) & 1) : b.j0 + q;
          deltas.push_back(k_.template hole_deltas<false>(b, i, j, b.ms[p][0], p));
        }
    k_.site_deltas =
        detail::to_device<Kokkos::View<HoleDeltas *, Mem>>("dlm::opml::site_deltas", deltas);
  }
  k_.bc = detail::to_device<Kokkos::View<Scalar *, Mem>>("dlm::opml::bc", t.bc);
  k_.bc_stride = t.bc_stride;
  k_.hole_psi = Kokkos::View<Scalar *, Mem>("dlm::opml::hole_psi", std::size_t(t.hole_mem));
  k_.site_psi = Kokkos::View<Scalar *, Mem>("dlm::opml::site_psi", std::size_t(t.site_mem));
  k_.dt2 = Scalar(t.dt2);
  k_.ortho = t.ortho ? 8 : 0;
  for (int p = 0; p < 2; ++p)
    for (int q = 0; q < kOctahedralNear; ++q)
      k_.hole_off[p][q] = t.hole_off[p][q];
  for (int i = 0; i < 81; ++i)
    k_.G[i] = Scalar(t.G[i]);
  for (int i = 0; i < 27; ++i)
    k_.B[i] = Scalar(t.B[i]);
  for (const OctahedralBox &b : t.boxes)
    for (int p = 0; p < 2; ++p)
      slots_ = std::max({slots_, b.mh[p][1] - b.mh[p][0] + 1, b.ms[p][1] - b.ms[p][0] + 1});
}

template <class Scalar, class Space>
void OctahedralPml<Scalar, Space>::apply(const Field u[3], const Field next[3]) {
  k_.ux = u[0];
  k_.uy = u[1];
  k_.uz = u[2];
  k_.px = next[0];
  k_.py = next[1];
  k_.pz = next[2];
  bool streamed = false;
  if constexpr (Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible) {
    if (family_ == KernelFamily::Host) {
      streamed = true;
      Kokkos::parallel_for("dlm::octahedral_pml::boxes",
                           BoxPolicy(int(k_.host_order.extent(0)), team_size_), k_);
    }
  }
  if (!streamed) {
    const int nh = int(k_.hole_rows.extent(0) / 3), ns = int(k_.site_rows.extent(0) / 3);
    using P2 = Kokkos::Rank<2>;
    Kokkos::parallel_for("dlm::octahedral_pml::holes",
                         Kokkos::MDRangePolicy<Space, P2, HolePointTag>({0, 0}, {nh, slots_}), k_);
    Kokkos::parallel_for("dlm::octahedral_pml::sites",
                         Kokkos::MDRangePolicy<Space, P2, SitePointTag>({0, 0}, {ns, slots_}), k_);
  }
  // Drop the references, so the engine's swap of levels owns them alone.
  k_.ux = k_.uy = k_.uz = {};
  k_.px = k_.py = k_.pz = {};
}

template <class Scalar, class Space>
std::vector<Scalar> OctahedralPml<Scalar, Space>::memory() const {
  std::vector<Scalar> m(memory_size());
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), k_.hole_psi);
  auto s = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), k_.site_psi);
  for (std::size_t i = 0; i < h.extent(0); ++i)
    m[i] = h(i);
  for (std::size_t i = 0; i < s.extent(0); ++i)
    m[h.extent(0) + i] = s(i);
  return m;
}

template <class Scalar, class Space>
void OctahedralPml<Scalar, Space>::set_memory(const std::vector<Scalar> &m) {
  if (m.size() != memory_size())
    throw std::invalid_argument("the octahedral PML's memory holds " +
                                std::to_string(memory_size()) + " values, not " +
                                std::to_string(m.size()));
  auto h = Kokkos::create_mirror_view(k_.hole_psi);
  auto s = Kokkos::create_mirror_view(k_.site_psi);
  for (std::size_t i = 0; i < h.extent(0); ++i)
    h(i) = m[i];
  for (std::size_t i = 0; i < s.extent(0); ++i)
    s(i) = m[h.extent(0) + i];
  Kokkos::deep_copy(k_.hole_psi, h);
  Kokkos::deep_copy(k_.site_psi, s);
}

#undef DLM_UNROLL
#undef DLM_ROW_LOOP

} // namespace dlm
