// Independent references for the engine's kernels, host only and in double:
// random media in every representation, and the acceleration of every site
// summed spring by spring straight from SpringSet (no gather entries, no
// stencil, no row tiles).
#pragma once

#include "dlm/lattice/site_medium.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

namespace dlm::test {

// A Full medium with random (not necessarily physical) coefficients per site.
inline SiteMedium random_full_medium(double a, const std::array<int, 3> &n, unsigned seed) {
  const StiffnessInversion inv(a);
  const Medium base = igel1995(3000, 2000, VoigtOrder::Standard);
  const Coefficients c0 = inv.solve(base);
  SiteMedium med;
  med.rep = Representation::Full;
  med.spacing = a;
  med.layout = FccLayout(n[0], n[1], n[2]);
  const std::size_t np = med.layout.padded_size();
  med.full.assign(np, c0);
  med.mass.assign(np, base.rho * 2 * a * a * a);
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(0.5, 1.5);
  for (std::size_t s = 0; s < np; ++s) {
    for (auto &x : med.full[s])
      x *= d(gen);
    med.mass[s] *= d(gen);
  }
  return med;
}

// The same random medium cut down to `rep`: Scaled takes site 0's
// coefficients times a random scale, Indexed two of its sites' sets, Uniform
// site 0's.
inline SiteMedium as_representation(SiteMedium med, Representation rep, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(0.5, 2.0);
  if (rep == Representation::Scaled) {
    med.rep = rep;
    med.table = {med.full[0]};
    med.scale.resize(med.full.size());
    for (auto &x : med.scale)
      x = d(gen);
  } else if (rep == Representation::Indexed) {
    med.rep = rep;
    med.table = {med.full[0], med.full[1]};
    med.table_mass = {med.mass[0], med.mass[1]};
    med.index.resize(med.full.size());
    for (std::size_t s = 0; s < med.index.size(); ++s)
      med.index[s] = std::uint8_t((s * 7919) % 2);
  } else if (rep == Representation::Uniform) {
    med.rep = rep;
    med.table = {med.full[0]};
    med.table_mass = {med.mass[0]};
  }
  return med;
}

// Coefficient g of the spring set at padded slot s, whatever the representation.
inline double coefficient_at(const SiteMedium &med, std::size_t s, int g) {
  switch (med.rep) {
  case Representation::Uniform:
    return med.table[0][g];
  case Representation::Scaled:
    return med.table[0][g] * med.scale[s];
  case Representation::Indexed:
    return med.table[med.index[s]][g];
  case Representation::Full:
    break;
  }
  return med.full[s][g];
}

// A site's mass: its medium's, half of it on the plane under a free surface.
inline double site_mass(const SiteMedium &med, bool free_surface, int s) {
  int i, j, m;
  med.layout.site_of(std::size_t(s), i, j, m);
  const bool on_plane = free_surface && FccLayout::k_of(i, j, m) == 0;
  return med.mass_at(std::size_t(s)) * (on_plane ? 0.5 : 1.0);
}

// Accelerations f/m at every interior site (indexed by padded slot) of the
// displacements u(slot) (3 components), spring by spring: every spring placed
// so that each of its sites in turn is the receiver; angles take their
// pivot's coefficient, bonds the mean of their ends'. Periodic axes wrap;
// elsewhere the halo's slots hold what u returns for them (zero for a rigid
// wall) and the medium of the interior site halo_source names; with a free
// surface (engine/spring_gather.hpp) a spring with a site above the top
// (k < 0) is not there, one with all of its sites in the top plane (k = 0)
// counts half, an xz or yz right angle pivoted in the plane with both arms
// below counts twice (it takes the halves of the two that straddle the
// plane), and the sites of that plane have half their medium's mass.
inline std::vector<Vec3> spring_by_spring_accelerations(const SiteMedium &med,
                                                        const std::array<bool, 3> &periodic,
                                                        bool free_surface,
                                                        const std::function<Vec3(int)> &u) {
  const FccLayout &L = med.layout;
  const int n[3] = {L.nx, L.ny, L.nz};
  auto slot = [&](int c[3]) {
    for (int ax = 0; ax < 3; ++ax)
      if (periodic[ax])
        c[ax] = ((c[ax] % n[ax]) + n[ax]) % n[ax];
    return L.index(c[0], c[1], FccLayout::m_of(c[2]));
  };
  auto medium_slot = [&](int s) {
    int i, j, m;
    L.site_of(std::size_t(s), i, j, m);
    return halo_source(L, periodic, i, j, m);
  };
  const SpringSet set(med.spacing);
  std::vector<Vec3> acc(L.padded_size(), Vec3::Zero());
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m) {
        const int k = FccLayout::k_of(i, j, m), t = L.index(i, j, m);
        Vec3 f = Vec3::Zero();
        for (const Spring &sp : set.springs())
          for (int role = 0; role < sp.sites; ++role) {
            int at[3];
            bool present = true, in_plane = free_surface, arms_below = true;
            double delta = 0;
            for (int l = 0; l < sp.sites; ++l) {
              int c[3] = {i + sp.site[l][0] - sp.site[role][0],
                          j + sp.site[l][1] - sp.site[role][1],
                          k + sp.site[l][2] - sp.site[role][2]};
              present = present && !(free_surface && c[2] < 0);
              in_plane = in_plane && c[2] == 0;
              arms_below = arms_below && (l == 0 ? c[2] == 0 : c[2] > 0);
              at[l] = slot(c);
              delta += sp.s[l].dot(u(at[l]));
            }
            if (!present)
              continue;
            const std::size_t m0 = medium_slot(at[0]), m1 = medium_slot(at[1]);
            const double c =
                sp.sites == 3
                    ? coefficient_at(med, m0, sp.group)
                    : 0.5 * (coefficient_at(med, m0, sp.group) + coefficient_at(med, m1, sp.group));
            const bool upright =
                sp.kind == SpringKind::PlanarAngle && sp.group != kFirstPlanarGroup;
            const double weight =
                in_plane ? 0.5 : (free_surface && upright && arms_below ? 2.0 : 1.0);
            f -= weight * c * delta * sp.s[role];
          }
        acc[t] = f / site_mass(med, free_surface, t);
      }
  return acc;
}

} // namespace dlm::test
