// Host-side access to an Engine state for tests: every interior site, and
// host copies of the six state arrays.
#pragma once

#include "dlm/engine/state.hpp"

#include <random>

namespace dlm::test {

template <class F> void for_sites(const FccLayout &L, F &&f) {
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m)
        f(i, j, FccLayout::k_of(i, j, m), L.index(i, j, m));
}

// Host copies of the state. Kokkos::create_mirror (not _view) so that the
// copy is distinct even on host spaces: the reflection test saves the state
// in one and overwrites the engine's with another.
template <class Scalar, class Space> struct HostState {
  using Mirror = typename Kokkos::View<Scalar *, Kokkos::LayoutRight,
                                       typename Space::memory_space>::HostMirror;
  Mirror ux, uy, uz, px, py, pz;
  explicit HostState(State<Scalar, Space> &s)
      : ux(Kokkos::create_mirror(s.ux)), uy(Kokkos::create_mirror(s.uy)),
        uz(Kokkos::create_mirror(s.uz)), px(Kokkos::create_mirror(s.px)),
        py(Kokkos::create_mirror(s.py)), pz(Kokkos::create_mirror(s.pz)) {}
  void push(State<Scalar, Space> &s) {
    Kokkos::deep_copy(s.ux, ux);
    Kokkos::deep_copy(s.uy, uy);
    Kokkos::deep_copy(s.uz, uz);
    Kokkos::deep_copy(s.px, px);
    Kokkos::deep_copy(s.py, py);
    Kokkos::deep_copy(s.pz, pz);
  }
  // Random displacements (normal, scaled by amp) at rest: u(t - dt) = u(t).
  void random_at_rest(const FccLayout &L, unsigned seed, double amp) {
    std::mt19937 gen(seed);
    std::normal_distribution<double> nd;
    for_sites(L, [&](int, int, int, int s) {
      ux(s) = px(s) = amp * nd(gen);
      uy(s) = py(s) = amp * nd(gen);
      uz(s) = pz(s) = amp * nd(gen);
    });
  }
  void pull(State<Scalar, Space> &s) {
    Kokkos::deep_copy(ux, s.ux);
    Kokkos::deep_copy(uy, s.uy);
    Kokkos::deep_copy(uz, s.uz);
    Kokkos::deep_copy(px, s.px);
    Kokkos::deep_copy(py, s.py);
    Kokkos::deep_copy(pz, s.pz);
  }
};

} // namespace dlm::test
