// Definitions of engine/pml_passes.hpp; included only by the generated
// instantiation units (CMakeLists.txt), one per (scalar, space).
#pragma once

#include "dlm/engine/pml_passes.hpp"
#include "dlm/lattice/positive_form.hpp"

#include <stdexcept>
#include <string>

namespace dlm {

namespace pml_kernels {

template <class Scalar, class Mem>
using Displacement = Kokkos::View<Scalar *, Kokkos::LayoutRight, Mem>;

// psi <- b psi + c q, the CFS recursive convolution (c = 0: not stretched).
// The passes compute in the run's scalar, like the interior kernels (float
// by default: what a GPU without fast doubles wants).
template <class Scalar>
KOKKOS_INLINE_FUNCTION Scalar convolve(Scalar psi, float b, float c, Scalar q) {
  return Scalar(b) * psi + Scalar(c) * q;
}

// 1. Arms: Delta = u_end - u_0, the split D_p, D_q = (Delta +- X) / 2, their
// memory and E = sum_a psi_a (zero where no arm of the position is stretched).
template <class Scalar, class Mem> struct Arms {
  PmlData<Scalar, Mem> d;
  Displacement<Scalar, Mem> ux, uy, uz;
  KOKKOS_INLINE_FUNCTION void operator()(const int r) const {
    const PmlGeometry &g = d.geometry;
    const Scalar *u[3] = {ux.data(), uy.data(), uz.data()};
    auto at = [&](int comp, int slot) { return slot < 0 ? Scalar(0) : u[comp][slot]; };
    const int *sl = &d.near_slot(r, 0);
    if (!d.arms_stretched(r)) {
      // Plain differences only: the position and its 6 arm ends.
      Scalar v0[3];
      for (int comp = 0; comp < 3; ++comp)
        v0[comp] = at(comp, sl[0]);
      for (int a = 0; a < kArmDirs; ++a) {
        const int e = sl[g.end[a]];
        const std::size_t rd = std::size_t(r) * kArmDirs + a;
        for (int comp = 0; comp < 3; ++comp) {
          d.delta(3 * rd + comp) = at(comp, e) - v0[comp];
          d.extra(3 * rd + comp) = Scalar(0);
        }
      }
      return;
    }
    Scalar v[kPmlPoints][3];
    for (int k = 0; k < kPmlPoints; ++k)
      for (int comp = 0; comp < 3; ++comp)
        v[k][comp] = at(comp, sl[k]);
    for (int a = 0; a < kArmDirs; ++a) {
      const std::size_t rd = std::size_t(r) * kArmDirs + a;
      const bool on = d.arm_c(2 * rd) != 0 || d.arm_c(2 * rd + 1) != 0;
      for (int comp = 0; comp < 3; ++comp) {
        const Scalar D = v[g.end[a]][comp] - v[0][comp];
        Scalar e = 0;
        if (on) {
          Scalar X = 0;
          for (int m = 0; m < 4; ++m)
            X += v[g.xp[a][m]][comp] - v[g.xp[a][m + 4]][comp];
          X /= Scalar(6);
          const Scalar Dw[2] = {Scalar(0.5) * (D + X), Scalar(0.5) * (D - X)};
          for (int w = 0; w < 2; ++w) {
            const float c = d.arm_c(2 * rd + w);
            if (c == 0)
              continue;
            Scalar &psi = d.arm_psi((2 * rd + w) * 3 + comp);
            psi = convolve(psi, d.arm_b(2 * rd + w), c, Dw[w]);
            e += psi;
          }
        }
        d.delta(3 * rd + comp) = D;
        d.extra(3 * rd + comp) = e;
      }
    }
  }
};

// 2. Forms: W = Q delta~ and Zw = Q (delta~ - delta) over a position's 36
// arm components (Zw = 0 where no arm is stretched).
template <class Scalar, class Mem> struct Forms {
  PmlData<Scalar, Mem> d;
  KOKKOS_INLINE_FUNCTION void operator()(const int r) const {
    const PmlGeometry &g = d.geometry;
    const int *id = &d.near_id(r, 0);
    Scalar G[kArmComponents], E[kArmComponents];
    bool stretched = false;
    for (int l = 0; l < kNearestCount; ++l) {
      const int o = id[g.owner_point[l]];
      const std::size_t rd = std::size_t(o) * kArmDirs + g.dir[l];
      for (int comp = 0; comp < 3; ++comp) {
        const Scalar dl = o < 0 ? Scalar(0) : d.delta(3 * rd + comp);
        const Scalar e = o < 0 ? Scalar(0) : d.extra(3 * rd + comp);
        G[3 * l + comp] = g.sign[l] > 0 ? dl + e : -(dl + e);
        E[3 * l + comp] = g.sign[l] > 0 ? e : -e;
        stretched = stretched || e != 0;
      }
    }
    const std::size_t base = std::size_t(r) * kArmComponents;
    const int q = d.form_of(r);
    if (q >= 0) {
      const Scalar *Q = &d.shared(std::size_t(q) * kArmComponents * kArmComponents);
      const Scalar c = d.form_scale_of(r);
      // Q is symmetric: column j times G[j], a loop the compiler vectorises.
      Scalar acc[kArmComponents] = {}, zacc[kArmComponents] = {};
      for (int j = 0; j < kArmComponents; ++j) {
        const Scalar *col = Q + j * kArmComponents;
        const Scalar x = G[j];
        for (int i = 0; i < kArmComponents; ++i)
          acc[i] += col[i] * x;
      }
      if (stretched)
        for (int j = 0; j < kArmComponents; ++j) {
          const Scalar *col = Q + j * kArmComponents;
          const Scalar x = E[j];
          for (int i = 0; i < kArmComponents; ++i)
            zacc[i] += col[i] * x;
        }
      for (int i = 0; i < kArmComponents; ++i) {
        d.W(base + i) = c * acc[i];
        d.Zw(base + i) = c * zacc[i];
      }
      return;
    }
    Scalar w[kArmComponents] = {}, z[kArmComponents] = {};
    for (int t = d.own_ptr(r); t < d.own_ptr(r + 1); ++t) {
      const PmlSpring &S = d.springs(d.own_spring(t));
      double dl = 0, ex = 0;
      for (int l = 0; l < S.arms; ++l)
        for (int comp = 0; comp < 3; ++comp) {
          dl += S.s[l][comp] * double(G[S.j[l] + comp]);
          ex += S.s[l][comp] * double(E[S.j[l] + comp]);
        }
      const double c = d.own_c(t);
      for (int l = 0; l < S.arms; ++l)
        for (int comp = 0; comp < 3; ++comp) {
          w[S.j[l] + comp] += Scalar(c * dl * S.s[l][comp]);
          z[S.j[l] + comp] += Scalar(c * ex * S.s[l][comp]);
        }
    }
    for (int i = 0; i < kArmComponents; ++i) {
      d.W(base + i) = w[i];
      d.Zw(base + i) = z[i];
    }
  }
};

// 3. Cotangents: Y = the arm's part of W at its two ends (signed), Z of Zw.
template <class Scalar, class Mem> struct Cotangents {
  PmlData<Scalar, Mem> d;
  KOKKOS_INLINE_FUNCTION void operator()(const int r) const {
    const PmlGeometry &g = d.geometry;
    const int *id = &d.near_id(r, 0);
    for (int a = 0; a < kArmDirs; ++a) {
      Scalar Yd[3] = {0, 0, 0}, Zd[3] = {0, 0, 0};
      for (int w = 0; w < 2; ++w) {
        const int l = g.slot_of[a][w], o = id[w ? 0 : g.end[a]];
        if (o < 0 || o >= d.n_springs)
          continue;
        const Scalar sg = w ? Scalar(1) : Scalar(-1);
        for (int comp = 0; comp < 3; ++comp) {
          Yd[comp] += sg * d.W(std::size_t(o) * kArmComponents + 3 * l + comp);
          Zd[comp] += sg * d.Zw(std::size_t(o) * kArmComponents + 3 * l + comp);
        }
      }
      for (int comp = 0; comp < 3; ++comp) {
        d.Y((std::size_t(r) * kArmDirs + a) * 3 + comp) = Yd[comp];
        d.Z((std::size_t(r) * kArmDirs + a) * 3 + comp) = Zd[comp];
      }
    }
  }
};

// 4. Sites: f~ - f = -sum_arms Z dDelta/du_t - sum_a psi_a[g_a], with
// g_a = sum_arms Y dD_a/du_t on the axes stretched at the site.
template <class Scalar, class Mem> struct Sites {
  PmlData<Scalar, Mem> d;
  Displacement<Scalar, Mem> px, py, pz;
  using Array = typename PmlData<Scalar, Mem>::template Array<Scalar>;
  // out += w V(o, a): an arm's cotangent, if position o holds one.
  KOKKOS_INLINE_FUNCTION void cot(const Array &V, int o, int a, Scalar w, Scalar *out) const {
    if (o < 0 || o >= d.n_cotangents)
      return;
    for (int comp = 0; comp < 3; ++comp)
      out[comp] += w * V((std::size_t(o) * kArmDirs + a) * 3 + comp);
  }
  KOKKOS_INLINE_FUNCTION void operator()(const int t) const {
    const PmlGeometry &g = d.geometry;
    const int r = d.corrected(t);
    const int *id = &d.near_id(r, 0);
    Scalar f[3] = {0, 0, 0};
    for (int a = 0; a < kArmDirs; ++a) {
      cot(d.Z, id[g.back[a]], a, Scalar(-1), f);
      cot(d.Z, id[0], a, Scalar(1), f);
    }
    const float *c = &d.site_c(3 * std::size_t(t));
    if (c[0] != 0 || c[1] != 0 || c[2] != 0) {
      Scalar ga[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      const Scalar *Y = d.Y.data();
      const PmlArmTerm *terms = d.arm_terms.data();
      const int nt = int(d.arm_terms.extent(0));
      for (int k = 0; k < nt; ++k) {
        const PmlArmTerm &T = terms[k];
        const int o = id[T.owner_point];
        if (o < 0 || o >= d.n_cotangents)
          continue;
        const Scalar *y = &Y[(std::size_t(o) * kArmDirs + T.dir) * 3];
        for (int a = 0; a < 3; ++a)
          for (int comp = 0; comp < 3; ++comp)
            ga[a][comp] += Scalar(T.w[a]) * y[comp];
      }
      for (int a = 0; a < 3; ++a) {
        if (c[a] == 0)
          continue;
        for (int comp = 0; comp < 3; ++comp) {
          Scalar &psi = d.site_psi(9 * std::size_t(t) + 3 * a + comp);
          psi = convolve(psi, d.site_b(3 * std::size_t(t) + a), c[a], ga[a][comp]);
          f[comp] -= psi;
        }
      }
    }
    const int s = d.corrected_slot(t);
    const Scalar k = Scalar(d.dt2_over_m(t));
    px(s) += k * f[0];
    py(s) += k * f[1];
    pz(s) += k * f[2];
  }
};

// A host vector as a View of memory space Mem; the vector is freed (the
// tables are twice the layer's memory while both exist).
template <class Mem, class T> Kokkos::View<T *, Mem> to_view(const char *label, std::vector<T> &v) {
  Kokkos::View<T *, Mem> out(Kokkos::view_alloc(std::string(label), Kokkos::WithoutInitializing),
                             v.size());
  auto h = Kokkos::create_mirror_view(out);
  for (std::size_t i = 0; i < v.size(); ++i)
    h(i) = v[i];
  Kokkos::deep_copy(out, h);
  std::vector<T>().swap(v);
  return out;
}

} // namespace pml_kernels

template <class Scalar, class Space> PmlPasses<Scalar, Space>::PmlPasses(PmlTables<Scalar> t) {
  using pml_kernels::to_view;
  d_.geometry = t.geometry;
  d_.n_arms = t.n_arms;
  d_.n_springs = t.n_springs;
  d_.n_cotangents = t.n_cotangents;
  d_.n_corrected = int(t.corrected.size());
  auto points = [](const char *label, std::vector<int> &v, int n) {
    typename PmlData<Scalar, Mem>::Points p{std::string(label), std::size_t(n),
                                            std::size_t(kPmlPoints)};
    auto h = Kokkos::create_mirror_view(p);
    for (int r = 0; r < n; ++r)
      for (int k = 0; k < kPmlPoints; ++k)
        h(r, k) = v[std::size_t(r) * kPmlPoints + k];
    Kokkos::deep_copy(p, h);
    std::vector<int>().swap(v);
    return p;
  };
  d_.near_slot = points("dlm::pml::near_slot", t.near_slot, t.n_arms);
  d_.near_id = points("dlm::pml::near_id", t.near_id, t.n_springs);
  d_.arms_stretched = to_view<Mem>("dlm::pml::arms_stretched", t.arms_stretched);
  d_.arm_b = to_view<Mem>("dlm::pml::arm_b", t.arm_b);
  d_.arm_c = to_view<Mem>("dlm::pml::arm_c", t.arm_c);
  d_.site_b = to_view<Mem>("dlm::pml::site_b", t.site_b);
  d_.site_c = to_view<Mem>("dlm::pml::site_c", t.site_c);
  d_.shared = to_view<Mem>("dlm::pml::shared", t.shared);
  d_.form_scale_of = to_view<Mem>("dlm::pml::form_scale_of", t.form_scale_of);
  d_.form_of = to_view<Mem>("dlm::pml::form_of", t.form_of);
  d_.own_ptr = to_view<Mem>("dlm::pml::own_ptr", t.own_ptr);
  d_.own_spring = to_view<Mem>("dlm::pml::own_spring", t.own_spring);
  d_.own_c = to_view<Mem>("dlm::pml::own_c", t.own_c);
  d_.springs = to_view<Mem>("dlm::pml::springs", t.springs);
  d_.arm_terms = to_view<Mem>("dlm::pml::arm_terms", t.arm_terms);
  d_.corrected = to_view<Mem>("dlm::pml::corrected", t.corrected);
  d_.corrected_slot = to_view<Mem>("dlm::pml::corrected_slot", t.corrected_slot);
  d_.dt2_over_m = to_view<Mem>("dlm::pml::dt2_over_m", t.dt2_over_m);
  using Array = typename PmlData<Scalar, Mem>::template Array<Scalar>;
  const std::size_t arms = std::size_t(t.n_arms) * kArmDirs * 3;
  d_.arm_psi = Array("dlm::pml::arm_psi", 2 * arms);
  d_.site_psi = Array("dlm::pml::site_psi", 9 * std::size_t(d_.n_corrected));
  d_.delta = Array("dlm::pml::delta", arms);
  d_.extra = Array("dlm::pml::extra", arms);
  d_.W = Array("dlm::pml::W", std::size_t(t.n_springs) * kArmComponents);
  d_.Zw = Array("dlm::pml::Zw", std::size_t(t.n_springs) * kArmComponents);
  d_.Y = Array("dlm::pml::Y", std::size_t(t.n_cotangents) * kArmDirs * 3);
  d_.Z = Array("dlm::pml::Z", std::size_t(t.n_cotangents) * kArmDirs * 3);
}

template <class Scalar, class Space>
void PmlPasses<Scalar, Space>::apply(const Field u[3], const Field next[3]) {
  using namespace pml_kernels;
  Kokkos::parallel_for("dlm::pml_arms", Kokkos::RangePolicy<Space>(0, d_.n_arms),
                       Arms<Scalar, Mem>{d_, u[0], u[1], u[2]});
  Kokkos::parallel_for("dlm::pml_forms", Kokkos::RangePolicy<Space>(0, d_.n_springs),
                       Forms<Scalar, Mem>{d_});
  Kokkos::parallel_for("dlm::pml_cotangents", Kokkos::RangePolicy<Space>(0, d_.n_cotangents),
                       Cotangents<Scalar, Mem>{d_});
  Kokkos::parallel_for("dlm::pml_sites", Kokkos::RangePolicy<Space>(0, d_.n_corrected),
                       Sites<Scalar, Mem>{d_, next[0], next[1], next[2]});
}

template <class Scalar, class Space> std::vector<Scalar> PmlPasses<Scalar, Space>::memory() const {
  auto a = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), d_.arm_psi);
  auto b = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), d_.site_psi);
  std::vector<Scalar> m(a.data(), a.data() + a.extent(0));
  m.insert(m.end(), b.data(), b.data() + b.extent(0));
  return m;
}

template <class Scalar, class Space>
void PmlPasses<Scalar, Space>::set_memory(const std::vector<Scalar> &m) {
  const std::size_t na = d_.arm_psi.extent(0), nb = d_.site_psi.extent(0);
  if (m.size() != na + nb)
    throw std::invalid_argument("PML memory: " + std::to_string(m.size()) +
                                " values; this layer holds " + std::to_string(na + nb));
  auto a = Kokkos::create_mirror_view(d_.arm_psi);
  auto b = Kokkos::create_mirror_view(d_.site_psi);
  for (std::size_t i = 0; i < na; ++i)
    a(i) = m[i];
  for (std::size_t i = 0; i < nb; ++i)
    b(i) = m[na + i];
  Kokkos::deep_copy(d_.arm_psi, a);
  Kokkos::deep_copy(d_.site_psi, b);
}

} // namespace dlm
