// Initial fields for the absorbing layers' stability runs, and what they
// watch (tests/test_pml.cpp, tests/test_octahedral_pml.cpp,
// perf/pml_stability.cpp).
#pragma once

#include "dlm/lattice/fcc_layout.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cmath>
#include <random>

namespace dlm {

// A smooth random bump at rest (u(t) = u(t - dt)) about the centre of an
// n^3 box: u_x = exp(-r^2 / 8) (1 + 0.1 N(0, 1)) at every site, r in index
// units. Any engine with layout() and state().ux, px.
template <class EngineT> void start_from_bump(EngineT &eng, int n, unsigned seed = 3) {
  const FccLayout &L = eng.layout();
  auto hx = Kokkos::create_mirror_view(eng.state().ux);
  auto hp = Kokkos::create_mirror_view(eng.state().px);
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  using T = typename decltype(hx)::value_type;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int m = 1; m <= n / 2; ++m) {
        const int k = FccLayout::k_of(i, j, m);
        const double r2 =
            std::pow(i - n / 2.0, 2) + std::pow(j - n / 2.0, 2) + std::pow(k - n / 2.0, 2);
        hx(L.index(i, j, m)) = hp(L.index(i, j, m)) = T(std::exp(-r2 / 8.0) * (1 + 0.1 * nd(gen)));
      }
  Kokkos::deep_copy(eng.state().ux, hx);
  Kokkos::deep_copy(eng.state().px, hp);
}

// The kinetic energy (up to m / 2 dt^2) of the sites of an n^3 box more than
// T sites from every face (the layers' interior), from u - u(t - dt), on the
// host: what the stability runs watch.
template <class EngineT> double interior_kinetic_energy(const EngineT &eng, int n, int T) {
  const FccLayout &L = eng.layout();
  const auto &s = eng.state();
  const auto u = std::array{Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.ux),
                            Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.uy),
                            Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.uz)};
  const auto p = std::array{Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.px),
                            Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.py),
                            Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pz)};
  double e = 0;
  for (int i = T; i < n - T; ++i)
    for (int j = T; j < n - T; ++j)
      for (int m = 1; m <= n / 2; ++m) {
        const int k = FccLayout::k_of(i, j, m);
        if (k < T || k >= n - T)
          continue;
        const int q = L.index(i, j, m);
        for (int c = 0; c < 3; ++c)
          e += std::pow(double(u[std::size_t(c)](q)) - double(p[std::size_t(c)](q)), 2);
      }
  return e;
}

} // namespace dlm
