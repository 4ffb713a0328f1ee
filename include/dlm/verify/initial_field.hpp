// Initial fields for the absorbing layers' stability runs
// (tests/test_pml.cpp, perf/pml_stability.cpp).
#pragma once

#include "dlm/lattice/fcc_layout.hpp"

#include <Kokkos_Core.hpp>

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

} // namespace dlm
