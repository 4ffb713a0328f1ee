// The spring gather, any medium: every spring a site belongs to, including
// angles pivoted at its neighbours (paper eqs. 3-4), gathered at the site
// itself (no atomics), one thread per site. Its coefficients come from a
// coefficient policy (engine/coefficients.hpp). This is the portable family:
// what a device runs; host spaces run the row kernels of
// engine/spring_rows.hpp over the same entries.
#pragma once

#include "dlm/engine/coefficients.hpp"
#include "dlm/engine/verlet.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/lattice/springs.hpp"

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <vector>

namespace dlm {

// One (spring, role) pair seen from the site that receives the force.
template <class Scalar> struct GatherEntry {
  int sites;      // 2 (bond) or 3 (angle)
  int role;       // which of the spring's sites the receiving site is
  int group;      // coefficient group
  int off[2][3];  // compact offset from the receiver to each spring site, per row parity
  Scalar s[3][3]; // s vectors of the spring's sites
};

// Free surface (a truncated lattice): a spring is there only if all of its
// `sites` sites (slots a, b and, for an angle, c) are. 1 or 0.
KOKKOS_FORCEINLINE_FUNCTION int spring_present(const std::uint8_t *present, int sites, int a, int b,
                                               int c) {
  return present[a] & present[b] & (sites == 3 ? present[c] : 1);
}

template <class Scalar, class Mem> struct SpringStep {
  using FV = typename Fields<Scalar, Mem>::View;
  using CV = typename Fields<Scalar, Mem>::ConstView;
  FccLayout L;
  CV ux, uy, uz;
  FV px, py, pz; // u(t-dt) in, u(t+dt) out (StepTag); acceleration out (AccelTag)
  Kokkos::View<const GatherEntry<Scalar> *, Mem> entries;
  Kokkos::View<const std::uint8_t *, Mem> present; // empty: all
  Damping<Scalar, Mem> damping;
  Scalar dt2;
  Scalar a2 = 1; // spacing squared: the host row kernel's table is at spacing 1

  KOKKOS_INLINE_FUNCTION bool present_at(const GatherEntry<Scalar> &E, int t, int p) const {
    return present.extent(0) == 0 || spring_present(present.data(), E.sites, t + E.off[p][0],
                                                    t + E.off[p][1], t + E.off[p][2]) != 0;
  }

  template <class Coef>
  KOKKOS_INLINE_FUNCTION void accel(const Coef &coef, int i, int j, int m, Scalar &ax, Scalar &ay,
                                    Scalar &az) const {
    const int p = FccLayout::parity(i, j);
    const int t = L.index(i, j, m);
    Scalar fx = 0, fy = 0, fz = 0;
    const int ne = int(entries.extent(0));
    for (int e = 0; e < ne; ++e) {
      const GatherEntry<Scalar> &E = entries(e);
      if (!present_at(E, t, p))
        continue;
      Scalar delta = 0;
      for (int l = 0; l < E.sites; ++l) {
        const int s = t + E.off[p][l];
        delta += E.s[l][0] * ux(s) + E.s[l][1] * uy(s) + E.s[l][2] * uz(s);
      }
      const int owner = t + E.off[p][0];
      const Scalar c =
          E.sites == 2 ? coef.bond(E.group, owner, t + E.off[p][1]) : coef.angle(E.group, owner);
      const Scalar cd = c * delta;
      fx -= cd * E.s[E.role][0];
      fy -= cd * E.s[E.role][1];
      fz -= cd * E.s[E.role][2];
    }
    const Scalar im = coef.inv_mass(t);
    ax = fx * im;
    ay = fy * im;
    az = fz * im;
  }

  // 1/2 c delta^2 summed over the springs this site owns (role 0 entries).
  template <class Coef>
  KOKKOS_INLINE_FUNCTION double owned_energy(const Coef &coef, int i, int j, int m) const {
    const int p = FccLayout::parity(i, j);
    const int t = L.index(i, j, m);
    double e = 0;
    const int ne = int(entries.extent(0));
    for (int n = 0; n < ne; ++n) {
      const GatherEntry<Scalar> &E = entries(n);
      if (E.role != 0 || !present_at(E, t, p))
        continue;
      double delta = 0;
      for (int l = 0; l < E.sites; ++l) {
        const int s = t + E.off[p][l];
        delta += double(E.s[l][0]) * ux(s) + double(E.s[l][1]) * uy(s) + double(E.s[l][2]) * uz(s);
      }
      const double c =
          E.sites == 2 ? coef.bond(E.group, t, t + E.off[p][1]) : coef.angle(E.group, t);
      e += 0.5 * c * delta * delta;
    }
    return e;
  }
};

// Binds a coefficient policy to the spring gather: one thread per site.
template <class Scalar, class Mem, class Coef> struct SpringKernel {
  SpringStep<Scalar, Mem> k;
  Coef coef;
  template <bool Step> KOKKOS_INLINE_FUNCTION void site(int i, int j, int m) const {
    Scalar ax, ay, az;
    k.accel(coef, i, j, m, ax, ay, az);
    const int t = k.L.index(i, j, m);
    advance<Step>(k.px(t), k.py(t), k.pz(t), k.ux(t), k.uy(t), k.uz(t), ax, ay, az, k.dt2,
                  Step ? k.damping.at(t) : Scalar(0));
  }
  KOKKOS_INLINE_FUNCTION void operator()(StepTag, int i, int j, int m) const {
    site<true>(i, j, m);
  }
  KOKKOS_INLINE_FUNCTION void operator()(AccelTag, int i, int j, int m) const {
    site<false>(i, j, m);
  }
  KOKKOS_INLINE_FUNCTION void operator()(EnergyTag, int i, int j, int m, double &acc) const {
    acc += k.owned_energy(coef, i, j, m);
  }
};

// Host: the gather list of every (spring, role) pair, for spacing a.
template <class Scalar>
std::vector<GatherEntry<Scalar>> build_gather_entries(const SpringSet &set, const FccLayout &L) {
  std::vector<GatherEntry<Scalar>> out;
  for (const auto &sp : set.springs()) {
    for (int role = 0; role < sp.sites; ++role) {
      GatherEntry<Scalar> e{};
      e.sites = sp.sites;
      e.role = role;
      e.group = sp.group;
      for (int l = 0; l < sp.sites; ++l) {
        const Offset d = sp.site[l] - sp.site[role];
        for (int p = 0; p < 2; ++p)
          e.off[p][l] = L.offset(d[0], d[1], d[2], p);
        for (int c = 0; c < 3; ++c)
          e.s[l][c] = Scalar(sp.s[l][c]);
      }
      out.push_back(e);
    }
  }
  return out;
}

} // namespace dlm
