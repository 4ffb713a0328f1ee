// The engine's kernels against theory: plane waves, energy, effective C,
// heterogeneous invariances, absorbing layers, backends.
#include "execspaces.hpp"
#include "host_state.hpp"
#include "spring_reference.hpp"

#include "dlm/engine/blow_up.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/engine/owner_blocks.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/gather_table.hpp" // generated at build time

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace dlm;
using dlm::test::for_sites;
using dlm::test::HostState;
using dlm::test::random_full_medium;

TEMPLATE_LIST_TEST_CASE("plane waves travel at the D(k) + Verlet phase velocity", "[engine]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const double a = 5.0;
  const int n = 16;
  for (const Medium &med : {isotropic(3000, 1700, 2400), igel1995(3000, 2000, VoigtOrder::Paper)}) {
    const StiffnessInversion inv(a);
    const auto c = inv.solve(med);
    const Stencil st = build_stencil(inv.springs(), c);
    const double mass = med.rho * 2 * a * a * a;
    const auto cert = certify(med, inv, c);
    const double dt = 0.5 * cert.dt_max;
    for (const auto &dir : std::vector<Offset>{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {2, 1, 0}}) {
      for (bool springs : {false, true}) {
        const Vec3 k = (2 * M_PI / (n * a)) * Vec3(dir[0], dir[1], dir[2]);
        Eigen::SelfAdjointEigenSolver<Mat3> eig(dynamical_matrix(st, a, k).real());
        const int mode = 2; // qP
        const Vec3 U = eig.eigenvectors().col(mode);
        const double omega =
            2 / dt * std::asin(0.5 * dt * std::sqrt(eig.eigenvalues()[mode] / mass));

        EngineOptions opt;
        opt.dt = dt;
        opt.grid.periodic = {true, true, true};
        opt.force_spring_kernel = springs;
        Engine<double, TEST_EXECSPACE> eng(uniform_site_medium(med, a, {n, n, n}), opt);
        HostState<double, TEST_EXECSPACE> h(eng.state());
        for_sites(eng.layout(), [&](int i, int j, int kk, int s) {
          const double phase = k.dot(a * Vec3(i, j, kk));
          h.ux(s) = U[0] * std::cos(phase);
          h.uy(s) = U[1] * std::cos(phase);
          h.uz(s) = U[2] * std::cos(phase);
          h.px(s) = U[0] * std::cos(phase + omega * dt);
          h.py(s) = U[1] * std::cos(phase + omega * dt);
          h.pz(s) = U[2] * std::cos(phase + omega * dt);
        });
        h.push(eng.state());
        const int steps = int(2.5 / (omega * dt)); // phase advance about 2.5 rad
        for (int s = 0; s < steps; ++s)
          eng.step();
        h.pull(eng.state());
        double cs = 0, sn = 0;
        for_sites(eng.layout(), [&](int i, int j, int kk, int s) {
          const double phase = k.dot(a * Vec3(i, j, kk));
          const double proj = U[0] * h.ux(s) + U[1] * h.uy(s) + U[2] * h.uz(s);
          cs += proj * std::cos(phase);
          sn += proj * std::sin(phase);
        });
        const double measured = std::atan2(sn, cs) / (steps * dt);
        INFO(med.label << " dir " << to_string(dir) << (springs ? " springs" : " stencil"));
        CHECK(measured == Approx(omega).epsilon(1e-6));
        CHECK(eng.uses_stencil() == !springs);
      }
    }
  }
}

TEMPLATE_LIST_TEST_CASE("energy is bounded at 0.95 dt_max and the check fires at 1.05", "[engine]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const double a = 5.0;
  const Medium med = igel1995(3000, 2000, VoigtOrder::Paper);
  const StiffnessInversion inv(a);
  const auto cert = certify(med, inv, inv.solve(med));
  for (double fraction : {0.95, 1.05}) {
    EngineOptions opt;
    opt.dt = fraction * cert.dt_max;
    opt.grid.periodic = {true, true, true};
    Engine<double, TEST_EXECSPACE> eng(uniform_site_medium(med, a, {8, 8, 8}), opt);
    HostState<double, TEST_EXECSPACE> h(eng.state());
    h.random_at_rest(eng.layout(), 1, 1e-3);
    h.push(eng.state());
    BlowUpCheck check;
    const double e0 = eng.energy().total();
    REQUIRE(e0 > 0);
    double worst = 0;
    std::string stop;
    long stopped_at = -1;
    for (int s = 1; s <= 10000 && stop.empty(); ++s) {
      eng.step();
      if (s % 100 == 0) {
        const auto e = eng.energy();
        worst = std::max(worst, std::abs(e.total() - e0) / e0);
        stop = check.check(s, eng.time(), e, eng.max_displacement(), a);
        if (!stop.empty())
          stopped_at = s;
      }
    }
    if (fraction < 1) {
      INFO("relative energy drift " << worst);
      CHECK(stop.empty());
      CHECK(worst < 1e-9);
    } else {
      INFO(stop);
      CHECK_FALSE(stop.empty());
      CHECK(stopped_at > 0);
      CHECK(stopped_at < 2000);
      CHECK_THAT(stop, Catch::Contains("blow-up") && Catch::Contains("step"));
    }
  }
}

namespace {
// What BlowUpCheck reads of an engine's energy and of its largest displacement.
struct MockEnergy {
  double kinetic, potential;
  double total() const { return kinetic + potential; }
};
struct MockExtreme {
  bool finite = true;
  double value = 0;
  std::array<int, 3> site{0, 0, 0};
};
} // namespace

TEST_CASE("the blow-up check sees kinetic growth that Verlet's conserved total hides", "[engine]") {
  // Above dt_max the discrete energy is indefinite: its total stays put while
  // the kinetic part grows without bound (perf/RESULTS.md, stability table).
  BlowUpCheck c;
  c.source_end = 1.0;
  CHECK(c.check(0, 0.5, MockEnergy{1.0, 0.0}, MockExtreme{}, 1.0).empty());
  CHECK(c.check(1, 2.0, MockEnergy{50.0, -49.0}, MockExtreme{}, 1.0).empty());
  CHECK_THAT(c.check(2, 3.0, MockEnergy{1e6, -1e6 + 1.0}, MockExtreme{}, 1.0),
             Catch::Contains("blow-up"));
}

TEST_CASE("the blow-up check names a float overflow, and an instability otherwise",
          "[engine][faults]") {
  auto fresh = [] {
    BlowUpCheck c;
    c.source_end = 1.0;
    c.overflow_u = 1.6e16;
    c.expected_u = 1e3;
    return c;
  };
  // The energy overflows while every displacement is finite.
  BlowUpCheck c = fresh();
  const std::string over =
      c.check(23, 0.02, MockEnergy{INFINITY, 0.0}, MockExtreme{true, 2e21, {}}, 5.0);
  CHECK_THAT(over, Catch::StartsWith("blow-up: float overflow at step 23") &&
                       Catch::Contains("lattice.precision = \"double\" or smaller source "
                                       "amplitudes") &&
                       !Catch::Contains("time step above"));
  // A non-finite displacement after |u| came near the overflow.
  c = fresh();
  CHECK(c.check(50, 0.5, MockEnergy{1.0, 0.0}, MockExtreme{true, 1e16, {}}, 5.0).empty());
  CHECK_THAT(c.check(100, 1.0, MockEnergy{NAN, 0.0}, MockExtreme{false, INFINITY, {}}, 5.0),
             Catch::StartsWith("blow-up: float overflow"));
  // From a normal size: an instability, as before.
  c = fresh();
  CHECK(c.check(50, 0.5, MockEnergy{1.0, 0.0}, MockExtreme{true, 1e-3, {}}, 5.0).empty());
  CHECK_THAT(c.check(100, 1.0, MockEnergy{NAN, 0.0}, MockExtreme{false, INFINITY, {}}, 5.0),
             Catch::StartsWith("blow-up: non-finite displacement") &&
                 Catch::Contains("likely cause: a time step above the stability limit"));
  // In double the remedy is the amplitude alone.
  c = fresh();
  c.precision = "double";
  CHECK_THAT(c.check(23, 0.02, MockEnergy{INFINITY, 0.0}, MockExtreme{true, 1e160, {}}, 5.0),
             Catch::StartsWith("blow-up: double overflow") &&
                 Catch::Contains("remedy: smaller source amplitudes") &&
                 !Catch::Contains("lattice.precision"));
}

TEST_CASE("sources and receivers off the lattice's sites are refused", "[engine]") {
  const Medium med = isotropic(3000, 1700, 2400);
  EngineOptions opt;
  opt.dt = 1e-4;
  Engine<double, Kokkos::DefaultExecutionSpace> eng(uniform_site_medium(med, 5, {8, 8, 8}), opt);
  CHECK_THROWS_WITH(eng.add_source({SiteForce{{1, 2, 2}, {0, 0, 1}}}),
                    Catch::Contains("not a lattice site"));
  CHECK_THROWS_WITH(eng.add_source({SiteForce{{8, 2, 2}, {0, 0, 1}}}),
                    Catch::Contains("not a lattice site"));
  CHECK_THROWS_WITH(eng.set_receivers({{SiteWeight{{3, 3, 3}, 1.0}}}, 10),
                    Catch::Contains("not a lattice site"));
  CHECK_NOTHROW(eng.add_source({SiteForce{{1, 2, 3}, {0, 0, 1}}}));
}

TEMPLATE_LIST_TEST_CASE("effective C through the engine's force kernel equals the input",
                        "[engine]", dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const double a = 5.0;
  const int n = 6;
  for (const Medium &med : {isotropic(3000, 1700, 2400), igel1995(3000, 2000, VoigtOrder::Paper),
                            vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30, 20)}) {
    for (bool springs : {false, true}) {
      EngineOptions opt;
      opt.dt = 1e-4;
      opt.grid.periodic = {true, true, true};
      opt.force_spring_kernel = springs;
      Engine<double, TEST_EXECSPACE> eng(uniform_site_medium(med, a, {n, n, n}), opt);
      const FccLayout &L = eng.layout();
      const double mass = med.rho * 2 * a * a * a;
      // Probe: unit displacement of component c at site 0; the force at site
      // -d is -K_d e_c, so the kernel's response gives every block K_d.
      std::array<Mat3, kStencilCount> K;
      for (int c = 0; c < 3; ++c) {
        HostState<double, TEST_EXECSPACE> h(eng.state());
        Kokkos::deep_copy(h.ux, 0.0);
        Kokkos::deep_copy(h.uy, 0.0);
        Kokkos::deep_copy(h.uz, 0.0);
        (c == 0 ? h.ux : c == 1 ? h.uy : h.uz)(L.index(0, 0, 1)) = 1.0;
        h.push(eng.state());
        const auto acc = eng.accelerations();
        for (int q = 0; q < kStencilCount; ++q) {
          const Offset d = stencil_offsets()[q];
          const int i = (n - d[0]) % n, j = (n - d[1]) % n, kk = (n - d[2]) % n;
          const int s = L.index(i, j, FccLayout::m_of(kk));
          for (int r = 0; r < 3; ++r)
            K[q](r, c) = -mass * acc[r][s];
        }
      }
      // The blocks give the acoustic tensor exactly (the k^2 term of D(k)):
      // -1/2 sum_d K_d (n.x_d)^2 = V Gamma(n).
      const double V = 2 * a * a * a;
      for (const auto &dir : sphere_directions(25)) {
        Mat3 G = Mat3::Zero();
        for (int q = 0; q < kStencilCount; ++q) {
          const Offset d = stencil_offsets()[q];
          const double nx = a * dir.dot(Vec3(d[0], d[1], d[2]));
          G -= 0.5 * nx * nx * K[q];
        }
        INFO(med.label << (springs ? " springs" : " stencil"));
        CHECK((G - V * christoffel(med.C, dir)).norm() <
              1e-10 * V * christoffel(med.C, dir).norm());
      }
      if (!springs)
        continue;
      // Homogeneous strain, spring by spring through the kernel's own gather
      // entries: the energy per particle is V/2 eps.C.eps, so C is recovered.
      EngineOptions box;
      box.dt = 1e-4;
      Engine<double, TEST_EXECSPACE> strained(uniform_site_medium(med, a, {n, n, n}), box);
      HostState<double, TEST_EXECSPACE> hs(strained.state());
      auto energy = [&](const Vec6 &eps) {
        Mat3 G;
        G << eps[0], eps[5] / 2, eps[4] / 2, eps[5] / 2, eps[1], eps[3] / 2, eps[4] / 2, eps[3] / 2,
            eps[2];
        for (int i = -2; i < n + 2; ++i)
          for (int j = -2; j < n + 2; ++j)
            for (int m = 0; m < L.nzh; ++m) { // halo too: the strain continues
              const Vec3 u = G * (a * Vec3(i, j, FccLayout::k_of(i, j, m)));
              const int s = L.index(i, j, m);
              hs.ux(s) = u[0];
              hs.uy(s) = u[1];
              hs.uz(s) = u[2];
            }
        hs.push(strained.state());
        return strained.spring_energy() / double(L.sites());
      };
      Mat6 C;
      for (int p = 0; p < 6; ++p)
        for (int q = 0; q < 6; ++q) {
          const Vec6 ep = Vec6::Unit(p), eq = Vec6::Unit(q);
          C(p, q) = (energy(ep + eq) - energy(ep) - energy(eq)) / V;
        }
      INFO(med.label);
      CHECK((C - med.C).norm() < 1e-10 * med.C.norm());
    }
  }
}

// The scaled medium's owner blocks split the homogeneous operator by owner:
// with every scale 1 they must add up, site by site, to build_stencil's 3x3
// blocks, which are summed spring by spring in other code (src/lattice/springs.cpp).
TEST_CASE("the scaled medium's owner blocks sum to the homogeneous stencil", "[engine]") {
  const double a = 5.0;
  const SpringSet set(a);
  const Coefficients c = StiffnessInversion(a).solve(igel1995(3000, 2000, VoigtOrder::Standard));
  const std::vector<double> packed = build_owner_blocks<double>(set, c);
  REQUIRE(int(packed.size()) == gather_table::kBlockNonzeros);
  std::array<Mat3, 1 + kStencilCount> sum;
  sum.fill(Mat3::Zero());
  std::array<int, 1 + kStencilCount> owners_of{};
  for (const auto &T : gather_table::kBlock) {
    int q = T.first;
    for (int bit = 0; bit < 9; ++bit)
      if ((T.mask >> bit) & 1)
        sum[T.site](bit / 3, bit % 3) += packed[q++];
    ++owners_of[T.site];
  }
  const Stencil st = build_stencil(set, c);
  double big = st.self.cwiseAbs().maxCoeff(), worst = (sum[0] - st.self).cwiseAbs().maxCoeff();
  for (int q = 0; q < kStencilCount; ++q) {
    big = std::max(big, st.neighbour[q].cwiseAbs().maxCoeff());
    worst = std::max(worst, (sum[1 + q] - st.neighbour[q]).cwiseAbs().maxCoeff());
  }
  INFO("largest difference " << worst << " against largest component " << big);
  CHECK(worst < 1e-12 * big);
  // Every site of the stencil is reached, the receiver by all 13 owners.
  CHECK(owners_of[0] == 1 + kNearestCount);
  for (int q = 0; q < kStencilCount; ++q)
    CHECK(owners_of[1 + q] > 0);
}

TEMPLATE_LIST_TEST_CASE("heterogeneous operator is symmetric, translation and rotation invariant",
                        "[engine]", dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const double a = 5.0;
  for (Representation rep :
       {Representation::Full, Representation::Scaled, Representation::Indexed}) {
    SiteMedium med = random_full_medium(a, {8, 8, 8}, 3);
    if (rep == Representation::Scaled) {
      med.rep = rep;
      med.table = {med.full[0]};
      std::mt19937 gen(9);
      std::uniform_real_distribution<double> d(0.5, 2.0);
      med.scale.resize(med.full.size());
      for (auto &x : med.scale)
        x = d(gen);
    } else if (rep == Representation::Indexed) {
      med.rep = rep;
      med.table = {med.full[0], med.full[1], med.full[2]};
      med.table_mass = {med.mass[0], med.mass[1], med.mass[2]};
      med.index.resize(med.full.size());
      for (std::size_t s = 0; s < med.index.size(); ++s)
        med.index[s] = std::uint8_t((s * 7919) % 3);
    }
    INFO(to_string(rep));
    std::mt19937 gen(4);
    std::normal_distribution<double> nd;
    EngineOptions opt;
    opt.dt = 1e-4;
    opt.grid.periodic = {true, true, true};
    Engine<double, TEST_EXECSPACE> eng(med, opt);
    const FccLayout &L = eng.layout();
    HostState<double, TEST_EXECSPACE> h(eng.state());
    // Symmetry: <v, f(u)> = <u, f(v)> (f = m a), which makes the energy conserved.
    std::vector<double> u(3 * L.padded_size(), 0.0), v(3 * L.padded_size(), 0.0);
    for_sites(L, [&](int, int, int, int s) {
      for (int c = 0; c < 3; ++c) {
        u[3 * s + c] = nd(gen);
        v[3 * s + c] = nd(gen);
      }
    });
    auto force_of = [&](const std::vector<double> &w) {
      for_sites(L, [&](int, int, int, int s) {
        h.ux(s) = w[3 * s];
        h.uy(s) = w[3 * s + 1];
        h.uz(s) = w[3 * s + 2];
      });
      h.push(eng.state());
      auto acc = eng.accelerations();
      std::vector<double> f(3 * L.padded_size(), 0.0);
      for_sites(L, [&](int, int, int, int s) {
        for (int c = 0; c < 3; ++c)
          f[3 * s + c] = med.mass_at(s) * acc[c][s];
      });
      return f;
    };
    const auto fu = force_of(u), fv = force_of(v);
    double vfu = 0, ufv = 0, scale = 0;
    for (std::size_t q = 0; q < u.size(); ++q) {
      vfu += v[q] * fu[q];
      ufv += u[q] * fv[q];
      scale += std::abs(v[q] * fu[q]);
    }
    INFO("v.f(u) = " << vfu << ", u.f(v) = " << ufv);
    CHECK(std::abs(vfu - ufv) < 1e-13 * scale);
    double fmax = 0;
    for (double x : fu)
      fmax = std::max(fmax, std::abs(x));
    // Translation: a uniform displacement exerts no force.
    std::vector<double> t(u.size(), 0.0);
    for_sites(L, [&](int, int, int, int s) {
      t[3 * s] = 0.3;
      t[3 * s + 1] = -0.2;
      t[3 * s + 2] = 0.5;
    });
    double ft = 0;
    for (double x : force_of(t))
      ft = std::max(ft, std::abs(x));
    CHECK(ft < 1e-12 * fmax);
  }
  // Rotation: a rigid rotation u = w x x (set in the halo too) exerts no force
  // on a non-periodic random lattice; a comparable strain does.
  SiteMedium med = random_full_medium(a, {10, 10, 10}, 8);
  EngineOptions opt;
  opt.dt = 1e-4;
  Engine<double, TEST_EXECSPACE> eng(med, opt);
  const FccLayout &L = eng.layout();
  HostState<double, TEST_EXECSPACE> h(eng.state());
  auto max_force = [&](const Mat3 &G) {
    for (int i = -2; i < L.nx + 2; ++i)
      for (int j = -2; j < L.ny + 2; ++j)
        for (int m = 0; m < L.nzh; ++m) {
          const Vec3 x = a * Vec3(i, j, FccLayout::k_of(i, j, m));
          const Vec3 uu = G * x;
          const int s = L.index(i, j, m);
          h.ux(s) = uu[0];
          h.uy(s) = uu[1];
          h.uz(s) = uu[2];
        }
    h.push(eng.state());
    const auto acc = eng.accelerations();
    double fm = 0;
    for_sites(L, [&](int, int, int, int s) {
      for (int c = 0; c < 3; ++c)
        fm = std::max(fm, std::abs(med.mass_at(s) * acc[c][s]));
    });
    return fm;
  };
  Mat3 W;
  W << 0, -0.3, 0.2, 0.3, 0, -0.1, -0.2, 0.1, 0;
  W *= 1e-3;
  Mat3 E;
  E << 0.1, 0.2, -0.1, 0.2, -0.3, 0.05, -0.1, 0.05, 0.2;
  E *= 1e-3;
  const double f_rot = max_force(W), f_strain = max_force(E);
  REQUIRE(f_strain > 0);
  CHECK(f_rot < 1e-12 * f_strain);
}
