// Boundaries and point sources: the absorbing layer's reflection (which sets
// kDefaultAbsorbingStrength), the free surface's energy, the spreading
// weights' moments, and Serial/OpenMP agreement of whole seismograms.
#include "execspaces.hpp"
#include "host_state.hpp"
#include "normal_incidence.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/scene/source.hpp"
#include "dlm/verify/group_velocity.hpp"
#include "dlm/verify/reference.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <random>
#include <string>

using namespace dlm;
using dlm::test::HostState;
using dlm::test::normal_incidence;
using dlm::test::NormalReflection;

TEMPLATE_LIST_TEST_CASE("absorbing layer reflects under 1 % at normal incidence at 5 and 10 "
                        "points per wavelength, under 2.5 % at 20",
                        "[boundary]", dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  // 10 points per wavelength is the design point. Long waves (20) see a
  // layer only 1.5 wavelengths thick: no strength gets them under ~1.8 %
  // with 30 sites (perf/run_absorbing_strength.sh), so they get a looser bound.
  // At 5 points per wavelength the pulse's short waves are so slow that its
  // coda is still passing the receiver when the echo comes: only the
  // reference-subtracted R is meaningful there, not the time-window one.
  struct Case {
    double ppw, R_max, energy_max;
    bool windows;
  };
  for (const Case &c :
       {Case{10, 0.01, 1e-4, true}, Case{5, 0.01, 1e-4, false}, Case{20, 0.025, 5e-4, true}}) {
    const NormalReflection r = normal_incidence<TEST_EXECSPACE>(kDefaultAbsorbingStrength,
                                                                kDefaultAbsorbingThickness, c.ppw);
    INFO("ppw " << c.ppw << ": R = " << r.R << " (incident " << r.incident << ", reflected "
                << r.reflected << "), time-window R " << r.R_window << ", energy ratio "
                << r.energy_ratio << ", growth " << r.growth);
    CHECK(r.incident > 0.2); // the receiver saw the pulse (dispersed at 5 ppw)
    CHECK(r.R < c.R_max);
    if (c.windows)
      CHECK(r.R_window < c.R_max);
    CHECK(r.energy_ratio < c.energy_max);
    // Damping only removes energy: E(t) never exceeds E(0).
    CHECK(r.growth <= 1e-6);
  }
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
namespace {

// A small closed scene: absorbing layers on all faces (the sponge, or the
// PML's kernels), a point force between sites, 4 receivers; returns the
// seismograms [3 * receiver + c][sample].
template <class Space>
std::vector<float> seismograms(const SiteMedium &med, double dt, bool pml = false) {
  const double a = med.spacing;
  const std::array<int, 3> n{med.layout.nx, med.layout.ny, med.layout.nz};
  const Medium igel = igel1995(3000, 2000, VoigtOrder::Paper);
  EngineOptions opt;
  opt.dt = dt;
  opt.absorber.thickness = {4, 4, 4, 4, 4, 4};
  opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, 4, 3000.0, a);
  if (pml) {
    opt.absorber.use_pml(4, 1e-3, 3000.0, a, 20.0);
    opt.absorber.pml.anisotropic = true; // Igel: what the backends compute, not a long run
  }
  Engine<float, Space> eng(med, opt);
  REQUIRE(eng.absorber() == std::string(pml ? "PML" : "sponge"));
  std::vector<SiteForce> forces;
  const std::array<double, 3> dir{0.6, -0.48, 0.64}; // unit
  for (const auto &sw : spread_weights({11.3 * a, 12.6 * a, 11.8 * a}, a, n))
    forces.push_back({sw.site, {1e9 * sw.w * dir[0], 1e9 * sw.w * dir[1], 1e9 * sw.w * dir[2]}});
  eng.add_source(forces);
  std::vector<std::vector<SiteWeight>> rec;
  for (const auto &x : std::vector<std::array<double, 3>>{
           {6.2, 6.7, 7.1}, {17.5, 12.0, 12.4}, {12.3, 17.9, 6.6}, {8.8, 15.1, 17.3}})
    rec.push_back(spread_weights({x[0] * a, x[1] * a, x[2] * a}, a, n));
  const int steps = 300;
  eng.set_receivers(rec, steps);
  for (int s = 0; s < steps; ++s) {
    eng.record(s);
    eng.step({ricker(eng.time(), 20.0, 0.06)});
  }
  const auto h = eng.recorded();
  std::vector<float> out;
  for (std::size_t r = 0; r < h.extent(0); ++r)
    for (std::size_t s = 0; s < h.extent(1); ++s)
      out.push_back(h(r, s));
  return out;
}

} // namespace

TEST_CASE("Serial and OpenMP give the same seismograms to 4 float epsilons of the peak",
          "[boundary]") {
  const double a = 5.0;
  const std::array<int, 3> n{24, 24, 24};
  const Medium igel = igel1995(3000, 2000, VoigtOrder::Paper);
  const StiffnessInversion inv(a);
  const Coefficients c = inv.solve(igel);
  const double dt = 0.5 * certify(igel, inv, c).dt_max;
  SiteMedium uniform = uniform_site_medium(igel, a, n);
  // Scaled: C and mass vary per site in [0.8, 1.2] (deterministic), so that
  // the spring gather, not the stencil, does the stepping.
  SiteMedium scaled;
  scaled.rep = Representation::Scaled;
  scaled.spacing = a;
  scaled.layout = uniform.layout;
  scaled.table = {c};
  const std::size_t np = scaled.layout.padded_size();
  for (std::size_t s = 0; s < np; ++s) {
    scaled.scale.push_back(1.0 + 0.2 * std::sin(0.37 * double(s)));
    scaled.mass.push_back(igel.rho * 2 * a * a * a * (1.0 + 0.2 * std::cos(0.23 * double(s))));
  }
  for (const SiteMedium *med : {&uniform, &scaled}) {
    const auto serial = seismograms<Kokkos::Serial>(*med, dt);
    const auto openmp = seismograms<Kokkos::OpenMP>(*med, dt);
    REQUIRE(serial.size() == openmp.size());
    double peak = 0, diff = 0;
    for (std::size_t q = 0; q < serial.size(); ++q) {
      peak = std::max(peak, double(std::abs(serial[q])));
      diff = std::max(diff, double(std::abs(serial[q] - openmp[q])));
    }
    INFO(to_string(med->rep) << ": max |serial - openmp| = " << diff
                             << ", max |serial| = " << peak);
    CHECK(std::isfinite(peak));
    CHECK(peak > 0);
    // No reduction enters the stepping: every site's update is the same
    // float expression on both backends, so in practice they are identical.
    CHECK(diff <= 4 * FLT_EPSILON * peak);
  }
  SECTION("the PML's passes too") {
    const auto serial = seismograms<Kokkos::Serial>(uniform, dt, true);
    const auto openmp = seismograms<Kokkos::OpenMP>(uniform, dt, true);
    const auto sponge = seismograms<Kokkos::OpenMP>(uniform, dt, false);
    REQUIRE(serial.size() == openmp.size());
    double peak = 0, diff = 0, apart = 0;
    for (std::size_t q = 0; q < serial.size(); ++q) {
      peak = std::max(peak, double(std::abs(serial[q])));
      diff = std::max(diff, double(std::abs(serial[q] - openmp[q])));
      apart = std::max(apart, double(std::abs(openmp[q] - sponge[q])));
    }
    INFO("PML: max |serial - openmp| = " << diff << ", max |serial| = " << peak
                                         << ", max |PML - sponge| = " << apart);
    CHECK(std::isfinite(peak));
    CHECK(peak > 0);
    CHECK(diff <= 4 * FLT_EPSILON * peak);
    // The layers' echoes reach the receivers: the PML's passes did run.
    CHECK(apart > 1e-3 * peak);
  }
}
#endif

TEST_CASE("spread weights keep the zeroth and first moments", "[boundary]") {
  const double a = 5.0;
  const std::array<int, 3> n{20, 16, 18};
  std::mt19937 gen(11);
  for (int trial = 0; trial < 200; ++trial) {
    // Two cells clear of every face: the central differences of
    // moment_forces move the point by +-a, and odd corners reach one further.
    std::array<double, 3> x;
    for (int c = 0; c < 3; ++c)
      x[c] = std::uniform_real_distribution<double>(3 * a, (n[c] - 4) * a)(gen);
    const auto w = spread_weights(x, a, n);
    double sum = 0;
    std::array<double, 3> centroid{0, 0, 0};
    bool even = true;
    for (const auto &sw : w) {
      sum += sw.w;
      for (int c = 0; c < 3; ++c)
        centroid[c] += sw.w * sw.site[c] * a;
      even = even && ((sw.site[0] + sw.site[1] + sw.site[2]) & 1) == 0;
    }
    CHECK(even);
    CHECK(std::abs(sum - 1) < 1e-12);
    for (int c = 0; c < 3; ++c)
      CHECK(std::abs(centroid[c] - x[c]) < 1e-12 * n[c] * a);

    // Moment tensor: no net force, and sum_s x_s (outer) f_s = M, the first
    // moment of the equivalent body force f = -div(M delta) (Aki & Richards).
    std::array<double, 6> M;
    for (auto &m : M)
      m = std::normal_distribution<double>(0, 1e15)(gen);
    const double T[3][3] = {{M[0], M[5], M[4]}, {M[5], M[1], M[3]}, {M[4], M[3], M[2]}};
    double norm = 0;
    for (const auto &row : T)
      for (double t : row)
        norm = std::max(norm, std::abs(t));
    const auto f = moment_forces(x, M, a, n);
    std::array<double, 3> total{0, 0, 0};
    double moment[3][3] = {};
    double fmax = 0;
    for (const auto &sf : f) {
      for (int i = 0; i < 3; ++i) {
        total[i] += sf.f[i];
        fmax = std::max(fmax, std::abs(sf.f[i]));
        for (int j = 0; j < 3; ++j)
          moment[i][j] += sf.site[i] * a * sf.f[j];
      }
    }
    for (int i = 0; i < 3; ++i) {
      CHECK(std::abs(total[i]) < 1e-12 * fmax * double(f.size()));
      for (int j = 0; j < 3; ++j) {
        INFO("moment(" << i << "," << j << ") = " << moment[i][j] << ", M = " << T[i][j]);
        CHECK(std::abs(moment[i][j] - T[i][j]) < 1e-10 * norm);
      }
    }
  }
}

TEMPLATE_LIST_TEST_CASE("free surface keeps the energy bounded", "[boundary]",
                        dlm::test::ExecSpaces) {
  using TEST_EXECSPACE = TestType;
  const double a = 5.0;
  for (const Medium &med : {isotropic(3000, 1700, 2400), igel1995(3000, 2000, VoigtOrder::Paper)})
    for (bool springs : {false, true}) {
      const StiffnessInversion inv(a);
      EngineOptions opt;
      opt.dt = 0.9 * certify(med, inv, inv.solve(med)).dt_max;
      opt.grid.free_surface = true;
      opt.force_spring_kernel = springs;
      Engine<double, TEST_EXECSPACE> eng(uniform_site_medium(med, a, {8, 8, 8}), opt);
      // The stencil below the surface row (which takes the spring gather), or
      // the spring gather everywhere.
      REQUIRE(eng.uses_stencil() == !springs);
      HostState<double, TEST_EXECSPACE> h(eng.state());
      h.random_at_rest(eng.layout(), 5, 1e-3);
      h.push(eng.state());
      const double e0 = eng.energy().total();
      REQUIRE(e0 > 0);
      double worst = 0;
      for (int s = 1; s <= 2000; ++s) {
        eng.step();
        if (s % 100 == 0)
          worst = std::max(worst, std::abs(eng.energy().total() - e0) / e0);
      }
      INFO(med.label << (springs ? " springs" : " stencil") << ": relative energy drift " << worst);
      CHECK(worst < 1e-9);
    }
}

namespace {

// Rayleigh speed of an isotropic half-space: the root in (0, vs) of
// (2 - c^2/vs^2)^2 = 4 sqrt(1 - c^2/vp^2) sqrt(1 - c^2/vs^2), by bisection.
double rayleigh_speed(double vp, double vs) {
  auto f = [&](double c) {
    const double s = c * c / (vs * vs), p = c * c / (vp * vp);
    return (2 - s) * (2 - s) - 4 * std::sqrt(1 - p) * std::sqrt(1 - s);
  };
  double lo = 0.5 * vs, hi = 0.999999 * vs; // f(lo) < 0 < f(hi)
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

} // namespace

// A vertical line force on the free surface (periodic y: a 2-D Lamb problem)
// sends a Rayleigh pulse along the surface; its speed between two surface
// receivers 300 m apart, from the peak of their cross-correlation, must be
// the Rayleigh speed, off by no more than the lattice's own S-wave dispersion
// at the pulse's wavelength (LatticeDispersion) plus 0.5 %. Measured with the
// half-cell surface of engine/spring_gather.hpp: -0.15 % (S dispersion
// -0.13 %); the truncated lattice with full mass and springs on its top plane
// gave -2.0 %, with only the mass halved +1.4 %.
TEST_CASE("the free surface carries Rayleigh waves at the Rayleigh speed", "[boundary][surface]") {
  using Space = Kokkos::DefaultExecutionSpace;
  const double a = 5.0, vp = 3000, vs = 1732, f0 = 15;
  const Medium med = isotropic(vp, vs, 2400);
  const int nx = 200, ny = 4, nz = 60, T = kDefaultAbsorbingThickness / 2;
  const StiffnessInversion inv(a);
  EngineOptions opt;
  opt.dt = 0.5 * certify(med, inv, inv.solve(med)).dt_max;
  opt.grid.periodic = {false, true, false};
  opt.grid.free_surface = true;
  opt.absorber.thickness = {T, T, 0, 0, 0, T};
  opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, T, vp, a);
  Engine<float, Space> eng(uniform_site_medium(med, a, {nx, ny, nz}), opt);
  const std::array<int, 3> points{nx, ny, nz};
  std::vector<SiteForce> line;
  for (int j = 0; j < ny; ++j)
    for (const auto &w : spread_weights({150.0, j * a, 0.0}, a, points))
      line.push_back({w.site, {0.0, 0.0, w.w}});
  eng.add_source(line);
  const double x1 = 450, x2 = 750, cR = rayleigh_speed(vp, vs), t0 = 1.2 / f0;
  const int steps = int(std::ceil(((x2 - 150) / cR + t0 + 1.5 / f0) / opt.dt));
  eng.set_receivers({spread_weights({x1, 0.5 * a, 0.0}, a, points),
                     spread_weights({x2, 0.5 * a, 0.0}, a, points)},
                    steps);
  for (int n = 0; n < steps; ++n) {
    eng.record(n);
    eng.step({1e9 * ricker(n * opt.dt, f0, t0)});
  }
  const auto u = eng.recorded();
  // uz inside a window of +-1.5/f0 about each receiver's expected arrival:
  // the Rayleigh pulse, clear of the P and S arrivals ahead of it.
  auto window = [&](int r, double x) {
    std::vector<double> w(steps, 0.0);
    const double tc = (x - 150) / cR + t0;
    for (int n = 0; n < steps; ++n)
      if (std::abs(n * opt.dt - tc) < 1.5 / f0)
        w[n] = u(3 * r + 2, n);
    return w;
  };
  const auto w1 = window(0, x1), w2 = window(1, x2);
  auto xcorr = [&](int lag) {
    double s = 0;
    for (int n = 0; n + lag < steps; ++n)
      s += w1[n] * w2[n + lag];
    return s;
  };
  int best = 1;
  for (int lag = 1; lag < steps - 1; ++lag)
    if (xcorr(lag) > xcorr(best))
      best = lag;
  const double cm = xcorr(best - 1), c0 = xcorr(best), cp = xcorr(best + 1);
  const double lag = best + 0.5 * (cm - cp) / (cm - 2 * c0 + cp); // parabolic peak
  const double c = (x2 - x1) / (lag * opt.dt);
  // The lattice's S waves at the pulse's wavenumber 2 pi f0 / cR: their
  // phase speed error, which the surface wave inherits to first order.
  const LatticeDispersion disp(med, a, opt.dt);
  const double eS = disp.phase_velocity(Vec3(1, 0, 0), 0, 2 * M_PI * f0 * vs / cR) / vs - 1;
  INFO("Rayleigh speed " << cR << " m/s, measured " << c << " m/s (" << 100 * (c / cR - 1)
                         << " %), lattice S dispersion " << 100 * eS << " %");
  CHECK(std::abs(c / cR - 1) < std::abs(eS) + 0.005);
}

namespace {

struct LambMisfit {
  double axis = 0, diagonal = 0; // relative L2 misfit of uz, receivers along x and along x = y
  double peak_axis = 0, peak_diagonal = 0; // max |uz| over the reference's
};

// A vertical point force (15 Hz Ricker) on a surface site of a Poisson
// half-space, receivers on surface sites about 200 m away along [100] and
// [110]: uz against Lamb's problem (lamb_vertical_surface) over a window
// that ends after the Rayleigh pulse, in a box whose walls send nothing back
// before the window ends (no absorbing layers to blur the measurement).
LambMisfit lamb_misfit(double a) {
  using Space = Kokkos::DefaultExecutionSpace;
  const double vs = 1732.0, vp = std::sqrt(3.0) * vs, rho = 2400, f0 = 15, t0 = 1.2 / f0;
  const double F = 1e10, r = 200;
  const Medium med = isotropic(vp, vs, rho);
  const double cR = vs * 2 / std::sqrt(3 + std::sqrt(3.0)); // Poisson solid
  const double t_end = r / cR + t0 + 1.5 / f0;
  // Walls at least (vp t_end + r) / 2 from the source (x+: beyond the receiver).
  auto even = [&](double metres) { return 2 * int(std::ceil(metres / a / 2)); };
  const int back = even(0.5 * (vp * t_end - r) + 20), side = even(0.5 * vp * t_end + 20);
  const int nx = back + even(0.5 * (vp * t_end + r) + 20), ny = 2 * side, nz = side;
  const StiffnessInversion inv(a);
  EngineOptions opt;
  opt.dt = 0.5 * certify(med, inv, inv.solve(med)).dt_max;
  opt.grid.free_surface = true;
  Engine<float, Space> eng(uniform_site_medium(med, a, {nx, ny, nz}), opt);
  const int is = back, js = side, d_axis = int(std::lround(r / a)),
            d_diag = int(std::lround(r / (a * std::sqrt(2.0))));
  const int steps = int(t_end / opt.dt) + 1;
  eng.add_source({SiteForce{{is, js, 0}, {0.0, 0.0, 1.0}}});
  eng.set_receivers(
      {{SiteWeight{{is + d_axis, js, 0}, 1.0}}, {SiteWeight{{is + d_diag, js + d_diag, 0}, 1.0}}},
      steps);
  for (int n = 0; n < steps; ++n) {
    eng.record(n);
    eng.step({F * ricker(n * opt.dt, f0, t0)});
  }
  const auto u = eng.recorded();
  const double k = M_PI * f0;
  auto force = [&](double t) { return F * ricker(t, f0, t0); };
  auto rate = [&](double t) { // dF/dt of the Ricker
    const double x = k * (t - t0);
    return F * k * (-2 * x) * (3 - 2 * x * x) * std::exp(-x * x);
  };
  LambMisfit out;
  auto misfit = [&](int rec, double dist, double &misfit, double &peak) {
    double e2 = 0, r2 = 0, pu = 0, pr = 0;
    for (int n = 0; n < steps; ++n) {
      const double ref = lamb_vertical_surface(dist, vs, rho, force, rate, n * opt.dt);
      e2 += std::pow(u(3 * rec + 2, n) - ref, 2);
      r2 += ref * ref;
      pu = std::max(pu, std::abs(double(u(3 * rec + 2, n))));
      pr = std::max(pr, std::abs(ref));
    }
    misfit = std::sqrt(e2 / r2);
    peak = pu / pr;
  };
  misfit(0, d_axis * a, out.axis, out.peak_axis);
  misfit(1, d_diag * a * std::sqrt(2.0), out.diagonal, out.peak_diagonal);
  return out;
}

} // namespace

TEST_CASE("Lamb's reference: Boussinesq's static limit, and nothing before the P wave",
          "[boundary][lamb]") {
  // A smooth step force reaches, long after the Rayleigh wave, the static
  // Boussinesq displacement F (1 - nu) / (2 pi mu r), nu = 1/4; nothing
  // moves before the P wave.
  const double vs = 1000, rho = 2000, r = 300, mu = rho * vs * vs, w = 0.01;
  auto step = [&](double t) { return 0.5 * (1 + std::tanh(t / w)); };
  auto rate = [&](double t) { return 0.5 / (w * std::pow(std::cosh(t / w), 2)); };
  const double late = lamb_vertical_surface(r, vs, rho, step, rate, 5.0);
  CHECK(std::abs(late / (0.75 / (2 * M_PI * mu * r)) - 1) < 1e-6);
  const double tp = r / (std::sqrt(3.0) * vs);
  CHECK(std::abs(lamb_vertical_surface(r, vs, rho, step, rate, tp - 10 * w)) < 1e-8 * late);
}

// Measured (float, OpenMP 2 threads): misfit 0.118 [100] and 0.107 [110] at
// a = 10 m, 0.030 and 0.023 at a = 5 m: order 2.0 and 2.2. The surface
// without the straddling angles' halves (in-plane springs halved only) gave
// 0.100 and 0.048 on [100], order 1.1, the Rayleigh pulse's amplitude low at
// first order (0.91 and 0.95 of the reference's). The misfits and peak
// ratios are in the INFO: `dlm_tests "[lamb]" -s` prints them.
TEST_CASE("a surface seismogram matches Lamb's problem within 10 % at a = 5 m, the misfit falling "
          "at an order above 1.7",
          "[boundary][surface][lamb][slow]") {
  const LambMisfit coarse = lamb_misfit(10), fine = lamb_misfit(5);
  const double p_axis = std::log2(coarse.axis / fine.axis),
               p_diag = std::log2(coarse.diagonal / fine.diagonal);
  INFO("misfit at a = 10 m: " << coarse.axis << " [100], " << coarse.diagonal
                              << " [110]; at a = 5 m: " << fine.axis << ", " << fine.diagonal
                              << "; observed order " << p_axis << ", " << p_diag
                              << "; peak |uz| over the reference's " << coarse.peak_axis << ", "
                              << coarse.peak_diagonal << " at 10 m, " << fine.peak_axis << ", "
                              << fine.peak_diagonal << " at 5 m");
  CHECK(p_axis > 1.7);
  CHECK(p_diag > 1.7);
  CHECK(fine.axis < 0.1);
  CHECK(fine.diagonal < 0.1);
}
