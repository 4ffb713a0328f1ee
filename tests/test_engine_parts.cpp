// The engine's components on their own, against references computed here
// from the cubic indices: the grid's periodic halo, the receivers' weighted
// sums, a source's force over its mass, and the sponge's quadratic profile.
#include "execspaces.hpp"
#include "host_state.hpp"

#include "dlm/core/medium.hpp"
#include "dlm/engine/absorbing_layers.hpp"
#include "dlm/engine/grid_halo.hpp"
#include "dlm/engine/site_receivers.hpp"
#include "dlm/engine/site_sources.hpp"
#include "dlm/lattice/site_medium.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>

using namespace dlm;
using dlm::test::for_sites;

namespace {

// A value of the cubic site (i, j, k) that no other site of the box shares.
double site_value(const FccLayout &L, int i, int j, int k) {
  return 1.0 + i + L.nx * (j + L.ny * double(k));
}

int wrap(int c, int n) { return ((c % n) + n) % n; }

} // namespace

TEMPLATE_LIST_TEST_CASE("the grid's halo holds the periodic image of every slot", "[engine][halo]",
                        dlm::test::ExecSpaces) {
  using Space = TestType;
  const FccLayout L(8, 6, 10);
  GridOptions grid;
  grid.periodic = {true, true, true};
  GridHalo<double, Space> halo(L, grid);
  CHECK_FALSE(halo.overlaps()); // one process
  typename GridHalo<double, Space>::Field f("f", L.padded_size());
  auto h = Kokkos::create_mirror_view(f);
  for_sites(L, [&](int i, int j, int k, int s) { h(s) = site_value(L, i, j, k); });
  Kokkos::deep_copy(f, h);
  halo.fill(f);
  Kokkos::deep_copy(h, f);
  int checked = 0, wrong = 0;
  for (int i = -2; i < L.nx + 2; ++i)
    for (int j = -2; j < L.ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const int k = FccLayout::k_of(i, j, m);
        const double want = site_value(L, wrap(i, L.nx), wrap(j, L.ny), wrap(k, L.nz));
        wrong += h(L.index(i, j, m)) != want;
        ++checked;
      }
  CHECK(checked == (L.nx + 4) * (L.ny + 4) * L.nzh);
  CHECK(wrong == 0);
}

TEMPLATE_LIST_TEST_CASE("receivers record the weighted sum of their sites' displacements",
                        "[engine][receivers]", dlm::test::ExecSpaces) {
  using Space = TestType;
  const FccLayout L(6, 6, 6);
  State<double, Space> s(L);
  dlm::test::HostState<double, Space> hs(s);
  for_sites(L, [&](int i, int j, int k, int q) {
    hs.ux(q) = site_value(L, i, j, k);
    hs.uy(q) = -2 * site_value(L, i, j, k);
    hs.uz(q) = 0.5 + k;
  });
  hs.push(s);
  const std::vector<std::vector<SiteWeight>> weights = {{{{0, 0, 0}, 0.25}, {{1, 1, 0}, 0.75}},
                                                        {{{2, 1, 1}, 1.0}}};
  SiteReceivers<double, Space> rec;
  rec.set(weights, 2, L, false);
  CHECK_FALSE(rec.reads_halo());
  rec.record(1, s);
  rec.record(2, s); // past the last sample: nothing
  const auto got = rec.recorded();
  REQUIRE(got.extent(0) == 6);
  REQUIRE(got.extent(1) == 2);
  for (std::size_t r = 0; r < weights.size(); ++r) {
    double want[3] = {0, 0, 0};
    for (const SiteWeight &w : weights[r]) {
      const double v = site_value(L, w.site[0], w.site[1], w.site[2]);
      want[0] += w.w * v;
      want[1] += w.w * (-2 * v);
      want[2] += w.w * (0.5 + w.site[2]);
    }
    for (int c = 0; c < 3; ++c) {
      CHECK(got(3 * r + c, 0) == 0.0);
      CHECK(got(3 * r + c, 1) == Approx(want[c]).epsilon(1e-15));
    }
  }
  CHECK_THROWS_WITH(rec.set({{{{1, 0, 0}, 1.0}}}, 2, L, false),
                    Catch::Contains("Engine::set_receivers") && Catch::Contains("lattice site"));
  Kokkos::View<double **, Kokkos::LayoutRight, Kokkos::HostSpace> wrong("wrong", 6, 3);
  CHECK_THROWS_WITH(rec.set_recorded(wrong), Catch::Contains("shape differs"));
}

TEMPLATE_LIST_TEST_CASE("a source adds force dt^2 / m / (1 + g) per unit amplitude",
                        "[engine][sources]", dlm::test::ExecSpaces) {
  using Space = TestType;
  const FccLayout L(6, 6, 6);
  State<double, Space> s(L);
  Kokkos::View<double *, Kokkos::HostSpace> mass("mass", L.padded_size());
  Kokkos::deep_copy(mass, 2.0);
  std::vector<double> damping(L.padded_size(), 0.0);
  const int q = L.index(2, 2, FccLayout::m_of(2));
  damping[q] = 0.25;
  const double dt = 0.1;
  SiteSources<double, Space> src;
  // The same site twice: its forces add up.
  CHECK(src.add({{{2, 2, 2}, {1, 0, 3}}, {{2, 2, 2}, {1, -4, 0}}}, L, dt, mass, damping) == 0);
  CHECK(src.add({{{0, 0, 0}, {0, 0, 1}}}, L, dt, mass, damping) == 1);
  src.inject({10.0}, s); // source 1 has no amplitude: left out
  dlm::test::HostState<double, Space> hs(s);
  Kokkos::deep_copy(hs.px, s.px);
  Kokkos::deep_copy(hs.py, s.py);
  Kokkos::deep_copy(hs.pz, s.pz);
  const double scale = 10.0 * dt * dt / 2.0 / 1.25;
  CHECK(hs.px(q) == Approx(2 * scale).epsilon(1e-15));
  CHECK(hs.py(q) == Approx(-4 * scale).epsilon(1e-15));
  CHECK(hs.pz(q) == Approx(3 * scale).epsilon(1e-15));
  CHECK(hs.pz(L.index(0, 0, FccLayout::m_of(0))) == 0.0);
  CHECK_THROWS_WITH(src.add({{{1, 0, 0}, {1, 0, 0}}}, L, dt, mass, damping),
                    Catch::Contains("Engine::add_source"));
}

TEMPLATE_LIST_TEST_CASE("the sponge's damping rises quadratically to eta_max dt / 2 at the face",
                        "[engine][absorber]", dlm::test::ExecSpaces) {
  using Space = TestType;
  const int n = 12, T = 4;
  const double dt = 1e-3, eta = 200.0;
  const SiteMedium med = uniform_site_medium(isotropic(3000, 1700, 2400), 5.0, {n, n, n});
  GridOptions grid;
  grid.periodic = {false, true, true};
  GridHalo<double, Space> halo(med.layout, grid);
  AbsorberOptions none;
  CHECK(
      std::string(AbsorbingLayers<double, Space>(med, none, grid, dt, KernelFamily::Portable, halo)
                      .kind()) == "none");
  AbsorberOptions opt;
  opt.thickness = {T, T, 0, 0, 0, 0};
  opt.sponge_eta_max = eta;
  const AbsorbingLayers<double, Space> layers(med, opt, grid, dt, KernelFamily::Portable, halo);
  CHECK(std::string(layers.kind()) == "sponge");
  CHECK(layers.memory_size() == 0);
  const auto &g = layers.damping();
  REQUIRE(g.size() == med.layout.padded_size());
  for (int i = 0; i < n; ++i) {
    const int j = 3, k = 1 + ((i + j) & 1); // a site of each row
    const double d = i < T ? double(T - i) / T : i > n - 1 - T ? double(i - (n - 1 - T)) / T : 0;
    CHECK(g[med.layout.index(i, j, FccLayout::m_of(k))] ==
          Approx(0.5 * dt * eta * d * d).epsilon(1e-15));
  }
}
