// A tiny host-only periodic FCC lattice for tests: an independent reference
// that evaluates the spring energy spring by spring, with no Kokkos and no
// stencil.
#pragma once

#include "dlm/lattice/springs.hpp"

#include <vector>

namespace dlm::test {

struct HostLattice {
  int n; // periodic cube of n^3 index points (n even); FCC sites only
  std::vector<Offset> sites;
  std::vector<int> index; // cubic index -> site, -1 on odd parity

  explicit HostLattice(int n_) : n(n_), index(n_ * n_ * n_, -1) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          if ((i + j + k) % 2 == 0) {
            index[(i * n + j) * n + k] = int(sites.size());
            sites.push_back({i, j, k});
          }
  }
  int site(Offset p) const {
    for (auto &c : p)
      c = ((c % n) + n) % n;
    return index[(p[0] * n + p[1]) * n + p[2]];
  }
  int size() const { return int(sites.size()); }

  // Total energy of displacements u (3 per site) with per-group coefficients.
  double energy(const SpringSet &set, const std::array<double, kCoefficientCount> &c,
                const std::vector<double> &u) const {
    double e = 0.0;
    for (const auto &p : sites)
      for (const auto &sp : set.springs()) {
        double delta = 0.0;
        for (int l = 0; l < sp.sites; ++l) {
          const int s = site(p + sp.site[l]);
          delta += sp.s[l].dot(Vec3(u[3 * s], u[3 * s + 1], u[3 * s + 2]));
        }
        e += 0.5 * c[sp.group] * delta * delta;
      }
    return e;
  }
};

} // namespace dlm::test
