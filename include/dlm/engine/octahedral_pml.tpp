// The octahedral PML's two passes (engine/octahedral_pml.hpp): included once
// per (Scalar, Space) by the generated instantiation units.
#pragma once

#include "dlm/engine/octahedral_pml.hpp"

#include <stdexcept>
#include <string>

namespace dlm {

// One damped axis at one point: the difference d (3 components) takes 1/s,
// the split second difference r takes 1/s^2 (two cascaded recursions).
// Memory m: psi of d, then the two cascades of r. Both passes use it.
template <class Scalar>
KOKKOS_FORCEINLINE_FUNCTION void stretch_axis(Scalar *m, Scalar b, Scalar c, Scalar d[3],
                                              Scalar r[3]) {
  for (int k = 0; k < 3; ++k) {
    m[k] = b * m[k] + c * d[k];
    d[k] += m[k];
    m[3 + k] = b * m[3 + k] + c * r[k];
    const Scalar r1 = r[k] + m[3 + k];
    m[6 + k] = b * m[6 + k] + c * r1;
    r[k] = r1 + m[6 + k];
  }
}

template <class Scalar, class Mem>
KOKKOS_INLINE_FUNCTION void OctahedralHolePass<Scalar, Mem>::operator()(int n) const {
  const int r0 = ref(n) >> 1, p = ref(n) & 1;
  Scalar s[kOctahedralNear][3];
  for (int t = 0; t < kOctahedralNear; ++t) {
    const int q = r0 + off[p][t];
    s[t][0] = ux(q);
    s[t][1] = uy(q);
    s[t][2] = uz(q);
  }
  Scalar g[3][3], rho[3][3]; // [axis][component]
  for (int k = 0; k < 3; ++k) {
    Scalar face = 0, corner = 0;
    for (int t = 0; t < 6; ++t)
      face += s[t][k];
    for (int t = 6; t < kOctahedralNear; ++t)
      corner += s[t][k];
    const Scalar est = Scalar(0.25) * face - Scalar(0.0625) * corner;
    for (int a = 0; a < 3; ++a) {
      g[a][k] = Scalar(0.5) * (s[2 * a + 1][k] - s[2 * a][k]);
      rho[a][k] = Scalar(0.5) * (s[2 * a + 1][k] + s[2 * a][k]) - est;
    }
  }
  for (int a = 0; a < 3; ++a) {
    const int m = mem(3 * n + a);
    if (m >= 0)
      stretch_axis(psi.data() + 9 * m, b(3 * n + a), c(3 * n + a), g[a], rho[a]);
  }
  for (int a = 0; a < 3; ++a)
    for (int r = 0; r < 3; ++r) {
      Scalar w = 0;
      for (int bb = 0; bb < 3; ++bb)
        for (int k = 0; k < 3; ++k)
          w += G[(3 * a + bb) * 9 + 3 * r + k] * g[bb][k];
      W(9 * n + 3 * a + r) = w;
    }
  Scalar v[3][3]; // pairs (x, y), (x, z), (y, z)
  constexpr int pa[3] = {0, 0, 1}, pb[3] = {1, 2, 2};
  for (int q = 0; q < 3; ++q)
    for (int r = 0; r < 3; ++r) {
      Scalar x = 0;
      for (int k = 0; k < 3; ++k)
        x += B[9 * q + 3 * r + k] * (rho[pa[q]][k] - rho[pb[q]][k]);
      v[q][r] = x;
    }
  for (int r = 0; r < 3; ++r) {
    Z(9 * n + r) = v[0][r] + v[1][r];
    Z(9 * n + 3 + r) = v[2][r] - v[0][r];
    Z(9 * n + 6 + r) = -v[1][r] - v[2][r];
  }
}

template <class Scalar, class Mem>
KOKKOS_INLINE_FUNCTION void OctahedralSitePass<Scalar, Mem>::operator()(int t) const {
  const int s0 = slot(t) >> 1, p = slot(t) & 1;
  int nb[kOctahedralNear];
  for (int q = 0; q < kOctahedralNear; ++q)
    nb[q] = 9 * near(kOctahedralNear * t + q);
  Scalar h[3][3], tr[3][3]; // D_a^T W_a and rho_a^T Z_a, [axis][component]
  for (int a = 0; a < 3; ++a)
    for (int r = 0; r < 3; ++r) {
      const int e = 3 * a + r;
      Scalar face = 0, corner = 0;
      for (int q = 0; q < 6; ++q)
        face += Z(nb[q] + e);
      for (int q = 6; q < kOctahedralNear; ++q)
        corner += Z(nb[q] + e);
      h[a][r] = Scalar(0.5) * (W(nb[2 * a] + e) - W(nb[2 * a + 1] + e));
      tr[a][r] = Scalar(0.5) * (Z(nb[2 * a] + e) + Z(nb[2 * a + 1] + e)) - Scalar(0.25) * face +
                 Scalar(0.0625) * corner;
    }
  for (int a = 0; a < 3; ++a) {
    const int m = mem(3 * t + a);
    if (m >= 0)
      stretch_axis(psi.data() + 9 * m, b(3 * t + a), c(3 * t + a), h[a], tr[a]);
  }
  // The interior kernel's force (the stencil's), to take back.
  const Scalar x0 = ux(s0), y0 = uy(s0), z0 = uz(s0);
  Scalar f[3] = {0, 0, 0};
  for (int n = 0; n < kStencilCount; ++n) {
    const int s = s0 + off[p][n];
    const Scalar dx = ux(s) - x0, dy = uy(s) - y0, dz = uz(s) - z0;
    for (int r = 0; r < 3; ++r)
      f[r] -= K[9 * n + 3 * r] * dx + K[9 * n + 3 * r + 1] * dy + K[9 * n + 3 * r + 2] * dz;
  }
  Scalar d[3];
  for (int r = 0; r < 3; ++r)
    d[r] = -(h[0][r] + h[1][r] + h[2][r]) - Scalar(2) * (tr[0][r] + tr[1][r] + tr[2][r]) - f[r];
  const Scalar w = Scalar(dt2(t));
  px(s0) += w * d[0];
  py(s0) += w * d[1];
  pz(s0) += w * d[2];
}

namespace detail {
template <class T, class Mem, class V>
Kokkos::View<T *, Mem> octahedral_upload(const char *name, const std::vector<V> &h) {
  Kokkos::View<T *, Mem> d(std::string(name), h.size());
  auto m = Kokkos::create_mirror_view(d);
  for (std::size_t i = 0; i < h.size(); ++i)
    m(i) = T(h[i]);
  Kokkos::deep_copy(d, m);
  return d;
}
} // namespace detail

template <class Scalar, class Space>
OctahedralPml<Scalar, Space>::OctahedralPml(const OctahedralPmlTables<Scalar> &t) {
  using detail::octahedral_upload;
  const FccLayout &L = t.L;
  hole_.ref = octahedral_upload<int, Mem>("dlm::opml::hole_ref", t.hole_ref);
  hole_.mem = octahedral_upload<int, Mem>("dlm::opml::hole_mem", t.hole_mem);
  hole_.b = octahedral_upload<Scalar, Mem>("dlm::opml::hole_b", t.hole_b);
  hole_.c = octahedral_upload<Scalar, Mem>("dlm::opml::hole_c", t.hole_c);
  hole_.psi = Kokkos::View<Scalar *, Mem>("dlm::opml::hole_psi", 9 * std::size_t(t.hole_blocks));
  const std::size_t nh = t.hole_ref.size();
  hole_.W = Kokkos::View<Scalar *, Mem>("dlm::opml::W", 9 * nh);
  hole_.Z = Kokkos::View<Scalar *, Mem>("dlm::opml::Z", 9 * nh);
  for (int p = 0; p < 2; ++p)
    for (int q = 0; q < kOctahedralNear; ++q)
      hole_.off[p][q] = t.hole_off[p][q];
  for (int i = 0; i < 81; ++i)
    hole_.G[i] = Scalar(t.G[i]);
  for (int i = 0; i < 27; ++i)
    hole_.B[i] = Scalar(t.B[i]);
  site_.slot = octahedral_upload<int, Mem>("dlm::opml::site_slot", t.site_slot);
  site_.near = octahedral_upload<int, Mem>("dlm::opml::site_near", t.site_near);
  site_.mem = octahedral_upload<int, Mem>("dlm::opml::site_mem", t.site_mem);
  site_.b = octahedral_upload<Scalar, Mem>("dlm::opml::site_b", t.site_b);
  site_.c = octahedral_upload<Scalar, Mem>("dlm::opml::site_c", t.site_c);
  site_.dt2 = octahedral_upload<double, Mem>("dlm::opml::dt2", t.dt2);
  site_.psi = Kokkos::View<Scalar *, Mem>("dlm::opml::site_psi", 9 * std::size_t(t.site_blocks));
  site_.W = hole_.W;
  site_.Z = hole_.Z;
  const auto offs = stencil_compact_offsets(L);
  for (int p = 0; p < 2; ++p)
    for (int n = 0; n < kStencilCount; ++n)
      site_.off[p][n] = offs.off[p][n];
  for (int i = 0; i < 162; ++i)
    site_.K[i] = Scalar(t.K[i]);
}

template <class Scalar, class Space>
void OctahedralPml<Scalar, Space>::apply(const Field u[3], const Field next[3]) {
  hole_.ux = u[0];
  hole_.uy = u[1];
  hole_.uz = u[2];
  Kokkos::parallel_for("dlm::octahedral_pml::holes", Kokkos::RangePolicy<Space>(0, holes()), hole_);
  site_.ux = u[0];
  site_.uy = u[1];
  site_.uz = u[2];
  site_.px = next[0];
  site_.py = next[1];
  site_.pz = next[2];
  Kokkos::parallel_for("dlm::octahedral_pml::sites", Kokkos::RangePolicy<Space>(0, sites()), site_);
  // Drop the references, so the engine's swap of levels owns them alone.
  hole_.ux = hole_.uy = hole_.uz = {};
  site_.ux = site_.uy = site_.uz = {};
  site_.px = site_.py = site_.pz = {};
}

template <class Scalar, class Space>
std::vector<Scalar> OctahedralPml<Scalar, Space>::memory() const {
  std::vector<Scalar> m(memory_size());
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hole_.psi);
  auto s = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), site_.psi);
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
  auto h = Kokkos::create_mirror_view(hole_.psi);
  auto s = Kokkos::create_mirror_view(site_.psi);
  for (std::size_t i = 0; i < h.extent(0); ++i)
    h(i) = m[i];
  for (std::size_t i = 0; i < s.extent(0); ++i)
    s(i) = m[h.extent(0) + i];
  Kokkos::deep_copy(hole_.psi, h);
  Kokkos::deep_copy(site_.psi, s);
}

} // namespace dlm
