// Both kernel families (engine/kernel_family.hpp) on every enabled backend:
// the host row kernels and the portable one-thread-per-site kernels (what a
// GPU runs), for all four medium representations, with and without a free
// surface and absorbing layers, in float and double. Each is checked against
// references that share no code with it: the springs summed one by one
// (tests/spring_reference.hpp), the damped Verlet update and the discrete
// energy written out here, and the other family's receiver traces.
#include "execspaces.hpp"
#include "host_state.hpp"
#include "spring_reference.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/scene/source.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

using namespace dlm;
using dlm::test::for_sites;
using dlm::test::HostState;

namespace {

template <class Space> std::vector<KernelFamily> families() {
  std::vector<KernelFamily> f{KernelFamily::Portable};
  if (kHostSpace<Space>)
    f.push_back(KernelFamily::Host);
  return f;
}

struct Boundaries {
  const char *name;
  std::array<bool, 3> periodic;
  bool free_surface;
  std::array<int, 6> absorbing;
};
const Boundaries kBoundaries[] = {
    {"periodic", {true, true, true}, false, {0, 0, 0, 0, 0, 0}},
    {"free surface, absorbing x and z+", {false, true, false}, true, {3, 3, 0, 0, 0, 4}},
};

// Damping g = eta dt / 2 of the absorbing layers at cubic index c, written
// out from the profile scene/absorbing.hpp documents: eta = eta_max (d/T)^2,
// d the depth into the layer, the largest over the faces.
double damping_g(const std::array<int, 6> &T, const int n[3], const int c[3], double eta_max,
                 double dt) {
  double eta = 0;
  for (int ax = 0; ax < 3; ++ax) {
    const int lo = T[2 * ax], hi = T[2 * ax + 1];
    if (lo > 0 && c[ax] < lo)
      eta = std::max(eta, eta_max * std::pow(double(lo - c[ax]) / lo, 2));
    if (hi > 0 && c[ax] > n[ax] - 1 - hi)
      eta = std::max(eta, eta_max * std::pow(double(c[ax] - (n[ax] - 1 - hi)) / hi, 2));
  }
  return 0.5 * eta * dt;
}

template <class Scalar> double tolerance() { return sizeof(Scalar) == 4 ? 1e-5 : 1e-12; }

// One representation, one boundary set, one family: accelerations, one damped
// step and the energy against the references.
template <class Scalar, class Space>
void check_family(Representation rep, bool springs, const Boundaries &b, KernelFamily family) {
  const double a = 5.0;
  const int nx = 10, ny = 8, nz = 22; // rows of 11 sites: whole row tiles and a partial one
  const SiteMedium med =
      test::as_representation(test::random_full_medium(a, {nx, ny, nz}, 5), rep, 9);
  const FccLayout &L = med.layout;
  EngineOptions opt;
  opt.dt = 1.0; // set below, once the accelerations' scale is known
  opt.grid.periodic = b.periodic;
  opt.grid.free_surface = b.free_surface;
  opt.absorber.thickness = b.absorbing;
  opt.force_spring_kernel = springs;
  opt.kernel = family;

  // Random u(t) and u(t - dt), independent: the step sees a moving state.
  std::vector<Vec3> u(L.padded_size(), Vec3::Zero()), p(L.padded_size(), Vec3::Zero());
  std::mt19937 gen(17);
  std::normal_distribution<double> nd;
  for_sites(L, [&](int, int, int, int s) {
    u[s] = 1e-3 * Vec3(nd(gen), nd(gen), nd(gen));
    p[s] = u[s] + 3e-4 * Vec3(nd(gen), nd(gen), nd(gen));
  });
  auto upload = [&](Engine<Scalar, Space> &eng) {
    HostState<Scalar, Space> h(eng.state());
    for_sites(L, [&](int, int, int, int s) {
      h.ux(s) = Scalar(u[s][0]);
      h.uy(s) = Scalar(u[s][1]);
      h.uz(s) = Scalar(u[s][2]);
      h.px(s) = Scalar(p[s][0]);
      h.py(s) = Scalar(p[s][1]);
      h.pz(s) = Scalar(p[s][2]);
    });
    h.push(eng.state());
  };
  // The reference sees the displacements the engine holds (rounded to Scalar).
  auto held = [&](const std::vector<Vec3> &w) {
    return [&w](int s) {
      return Vec3(double(Scalar(w[s][0])), double(Scalar(w[s][1])), double(Scalar(w[s][2])));
    };
  };
  const auto ref = test::spring_by_spring_accelerations(med, b.periodic, b.free_surface, held(u));
  double amax = 0, umax = 0;
  for_sites(L, [&](int, int, int, int s) {
    amax = std::max(amax, ref[s].norm());
    umax = std::max(umax, u[s].norm());
  });
  REQUIRE(amax > 0);
  // dt^2 |a| ~ |u|: the step's force term weighs as much as its inertia.
  opt.dt = std::sqrt(umax / amax);
  opt.absorber.sponge_eta_max = 0.6 / opt.dt; // g up to 0.3 in the layers
  Engine<Scalar, Space> eng(med, opt);
  REQUIRE(eng.kernel_family() == family);
  REQUIRE(eng.uses_stencil() == (rep == Representation::Uniform && !springs));
  const std::string what = std::string(to_string(rep)) + (springs ? " (springs)" : "") + ", " +
                           b.name + ", " + to_string(family) + ", " +
                           (sizeof(Scalar) == 4 ? "float" : "double") + " on " + Space::name();
  INFO(what);
  const double tol = tolerance<Scalar>();

  // 1. Accelerations (the Accel pass).
  upload(eng);
  const auto acc = eng.accelerations();
  double worst = 0;
  for_sites(L, [&](int, int, int, int s) {
    worst = std::max(worst, (Vec3(acc[0][s], acc[1][s], acc[2][s]) - ref[s]).norm());
  });
  INFO("acceleration: max difference " << worst << " of max " << amax);
  CHECK(worst < tol * amax);

  // 2. Energy: E = sum m |u - p|^2 / (2 dt^2) - 1/2 sum m p.a(u), the
  // potential's K u = -m a(u) taken from the reference.
  double kin = 0, pot = 0;
  for_sites(L, [&](int, int, int, int s) {
    const double m = test::site_mass(med, b.free_surface, s);
    const Vec3 us = held(u)(s), ps = held(p)(s);
    kin += 0.5 * m * (us - ps).squaredNorm() / (opt.dt * opt.dt);
    pot -= 0.5 * m * ps.dot(ref[s]);
  });
  const auto e = eng.energy();
  INFO("energy: kinetic " << e.kinetic << " (reference " << kin << "), potential " << e.potential
                          << " (reference " << pot << ")");
  CHECK(std::abs(e.kinetic - kin) < tol * kin);
  CHECK(std::abs(e.potential - pot) < 10 * tol * (std::abs(pot) + kin));

  // 3. One damped Verlet step (the Step pass):
  // u+ = (2u - (1 - g) p + dt^2 a) / (1 + g).
  upload(eng);
  eng.step();
  HostState<Scalar, Space> h(eng.state());
  h.pull(eng.state());
  const int n[3] = {nx, ny, nz};
  double worst_step = 0, scale = 0, gmax = 0;
  for_sites(L, [&](int i, int j, int k, int s) {
    const int c[3] = {i, j, k};
    const double g = damping_g(opt.absorber.thickness, n, c, opt.absorber.sponge_eta_max, opt.dt);
    gmax = std::max(gmax, g);
    const Vec3 want = (2 * held(u)(s) - (1 - g) * held(p)(s) + opt.dt * opt.dt * ref[s]) / (1 + g);
    const Vec3 got(h.ux(s), h.uy(s), h.uz(s));
    worst_step = std::max(worst_step, (got - want).norm());
    scale = std::max(scale, want.norm());
  });
  INFO("step: max difference " << worst_step << " of max " << scale << ", largest g " << gmax);
  CHECK(worst_step < 10 * tol * scale);
  const bool absorbing =
      *std::max_element(opt.absorber.thickness.begin(), opt.absorber.thickness.end()) > 0;
  CHECK((gmax > 0.1) == absorbing); // the damping is really exercised
}

} // namespace

TEMPLATE_LIST_TEST_CASE("portable and host kernels equal the springs summed one by one",
                        "[engine][portable]", dlm::test::ExecSpaces) {
  for (const Boundaries &b : kBoundaries)
    for (KernelFamily family : families<TestType>()) {
      for (Representation rep : {Representation::Uniform, Representation::Scaled,
                                 Representation::Indexed, Representation::Full}) {
        check_family<double, TestType>(rep, false, b, family);
        check_family<float, TestType>(rep, false, b, family);
      }
      // The uniform medium through the spring gather too (the stencil above).
      check_family<double, TestType>(Representation::Uniform, true, b, family);
      check_family<float, TestType>(Representation::Uniform, true, b, family);
    }
}

TEMPLATE_LIST_TEST_CASE("lattice.kernel resolves per execution space", "[engine][portable]",
                        dlm::test::ExecSpaces) {
  if constexpr (kHostSpace<TestType>) {
    CHECK(resolve_kernel_family<TestType>(KernelFamily::Auto) == KernelFamily::Host);
    CHECK(resolve_kernel_family<TestType>(KernelFamily::Host) == KernelFamily::Host);
  } else {
    CHECK(resolve_kernel_family<TestType>(KernelFamily::Auto) == KernelFamily::Portable);
    CHECK_THROWS_WITH(resolve_kernel_family<TestType>(KernelFamily::Host),
                      Catch::Contains("lattice.kernel") && Catch::Contains("host") &&
                          Catch::Contains("portable"));
  }
  CHECK(resolve_kernel_family<TestType>(KernelFamily::Portable) == KernelFamily::Portable);
  CHECK_THROWS_WITH(parse_kernel_family("gpu", "lattice.kernel"),
                    Catch::Contains("lattice.kernel") && Catch::Contains("\"gpu\"") &&
                        Catch::Contains("\"portable\""));
}

namespace {

// Receiver traces of a small heterogeneous scene (a scaled medium with a
// density and stiffness contrast, free surface, absorbing layers, a point
// force below the surface) run by one family.
template <class Scalar, class Space> auto traces(KernelFamily family, int steps) {
  const double a = 5.0;
  const int nx = 24, ny = 20, nz = 22;
  const Medium base = isotropic(3000, 1700, 2400);
  const StiffnessInversion inv(a);
  const Coefficients c = inv.solve(base);
  SiteMedium med = uniform_site_medium(base, a, {nx, ny, nz});
  med.rep = Representation::Scaled;
  const FccLayout &L = med.layout;
  med.scale.assign(L.padded_size(), 1.0);
  med.mass.assign(L.padded_size(), med.table_mass[0]);
  for (int i = -2; i < nx + 2; ++i)
    for (int j = -2; j < ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const int k = FccLayout::k_of(i, j, m);
        // A dipping stiff layer: scale 2 (and twice the density) below it.
        const double f = (k + 0.3 * i > 10) ? 2.0 : 1.0;
        med.scale[L.index(i, j, m)] = f;
        med.mass[L.index(i, j, m)] = f * med.table_mass[0];
      }
  EngineOptions opt;
  opt.dt = 0.5 * certify(base, inv, c).dt_max;
  opt.grid.free_surface = true;
  opt.absorber.thickness = {4, 4, 4, 4, 0, 4};
  opt.absorber.sponge_eta_max = 0.5 / opt.dt;
  opt.kernel = family;
  Engine<Scalar, Space> eng(med, opt);
  std::vector<SiteForce> forces;
  for (const auto &w : spread_weights({60.0, 50.0, 15.0}, a, {nx, ny, nz}))
    forces.push_back({w.site, {0.0, 0.3 * w.w, w.w}});
  eng.add_source(forces);
  eng.set_receivers({spread_weights({80.0, 52.5, 0.0}, a, {nx, ny, nz}),
                     spread_weights({42.5, 60.0, 40.0}, a, {nx, ny, nz})},
                    steps);
  for (int n = 0; n < steps; ++n) {
    eng.record(n);
    const double t = n * opt.dt, t0 = 40 * opt.dt, w = 10 * opt.dt;
    eng.step({1e9 * (1 - 2 * std::pow((t - t0) / w, 2)) * std::exp(-std::pow((t - t0) / w, 2))});
  }
  return eng.recorded();
}

} // namespace

TEMPLATE_LIST_TEST_CASE("both kernel families record the same seismograms", "[engine][portable]",
                        dlm::test::ExecSpaces) {
  if constexpr (!kHostSpace<TestType>) {
    SUCCEED("one family on a device: the force test covers it");
  } else {
    auto compare = [](const auto &x, const auto &y, double tol, const char *what) {
      double peak = 0, worst = 0;
      for (std::size_t r = 0; r < x.extent(0); ++r)
        for (std::size_t n = 0; n < x.extent(1); ++n) {
          peak = std::max(peak, std::abs(double(x(r, n))));
          worst = std::max(worst, std::abs(double(x(r, n)) - double(y(r, n))));
        }
      INFO(what << " on " << TestType::name() << ": max difference " << worst << " of peak "
                << peak);
      REQUIRE(peak > 0);
      CHECK(worst < tol * peak);
    };
    const int steps = 300;
    compare(traces<double, TestType>(KernelFamily::Host, steps),
            traces<double, TestType>(KernelFamily::Portable, steps), 1e-12, "double");
    compare(traces<float, TestType>(KernelFamily::Host, steps),
            traces<float, TestType>(KernelFamily::Portable, steps), 1e-5, "float");
  }
}

// A source that names a site many times acts as the sum of its forces: the
// engine merges them (inject adds in parallel; repeated sites would race).
TEMPLATE_LIST_TEST_CASE("a source's repeated sites add up", "[engine][portable]",
                        dlm::test::ExecSpaces) {
  const double a = 5.0;
  const Medium med = isotropic(3000, 1700, 2400);
  EngineOptions opt;
  opt.dt = 1e-4;
  opt.grid.periodic = {true, true, true};
  auto displacement = [&](const std::vector<SiteForce> &forces) {
    Engine<double, TestType> eng(uniform_site_medium(med, a, {8, 8, 8}), opt);
    eng.add_source(forces);
    eng.step({1.0});
    HostState<double, TestType> h(eng.state());
    h.pull(eng.state());
    return double(h.uz(eng.layout().index(4, 4, FccLayout::m_of(4))));
  };
  const std::vector<SiteForce> once{{{4, 4, 4}, {0.0, 0.0, 1e6}}};
  const std::vector<SiteForce> many(1000, SiteForce{{4, 4, 4}, {0.0, 0.0, 1e3}});
  const double u1 = displacement(once), u2 = displacement(many);
  REQUIRE(u1 != 0);
  CHECK(std::abs(u2 - u1) < 1e-12 * std::abs(u1));
}
