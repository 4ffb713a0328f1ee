// The engine against the Stokes solution (Aki & Richards 4.23): a point force
// in a homogeneous isotropic whole space, receivers 1.5 S wavelengths away.
#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/verify/verify.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace dlm;

TEST_CASE("the Stokes reference satisfies its own far-field limits", "[accuracy]") {
  // Far away along the force, only the P term survives: u_z = F(t - r/vp)/(4 pi rho vp^2 r)
  // plus a near-field part that decays as 1/r^2 relative to it.
  auto F = [](double t) { return t > 0 ? std::sin(40 * t) * std::exp(-20 * t) : 0.0; };
  const double vp = 3000, vs = 1700, rho = 2400, r = 3e6;
  for (double t : {r / vp + 0.02, r / vp + 0.05}) {
    const auto u = stokes_point_force({0, 0, r}, {0, 0, 1}, vp, vs, rho, F, t, 200000);
    const double far = F(t - r / vp) / (4 * M_PI * rho * vp * vp * r);
    CHECK(u[2] / far == Approx(1.0).epsilon(5e-4)); // near field ~ 1/(k r)
    CHECK(std::abs(u[0]) < 1e-12 * std::abs(far));
  }
  // Broadside, only S: u_z = F(t - r/vs) / (4 pi rho vs^2 r).
  const double t = r / vs + 0.03;
  const auto u = stokes_point_force({r, 0, 0}, {0, 0, 1}, vp, vs, rho, F, t, 200000);
  CHECK(u[2] / (F(t - r / vs) / (4 * M_PI * rho * vs * vs * r)) == Approx(1.0).epsilon(5e-4));
}

TEST_CASE("point-force seismograms converge to Stokes at second order", "[accuracy][slow]") {
  StokesCase c;
  c.spacing = 10;
  c.ppw = 8;
  const auto coarse = stokes_misfit<double, Kokkos::DefaultExecutionSpace>(c);
  c.ppw = 16;
  const auto fine = stokes_misfit<double, Kokkos::DefaultExecutionSpace>(c);
  INFO("misfit at 8 ppw " << coarse.misfit << ", at 16 ppw " << fine.misfit);
  // The misfit is the lattice's dispersion (phase error -2.5 % qS mean at 8
  // points per S wavelength, accumulated over 1.5 wavelengths and the pulse's
  // higher frequencies); halving the spacing must divide it by about 4.
  CHECK(fine.misfit < 0.12);
  CHECK(coarse.misfit / fine.misfit > 3.5);
  CHECK(coarse.misfit / fine.misfit < 6.0);
}

TEST_CASE("a run at the planned time step is no farther from Stokes than one at 0.5 dt_max",
          "[accuracy][plan]") {
  // stokes_misfit's geometry at 10 points per S wavelength (its domain keeps
  // every echo out of the window, so 10 layer sites do), as a scene without
  // time.dt, whose plan gives the fraction of dt_max.
  StokesCase c;
  c.ppw = 10;
  c.absorbing = 10;
  const double a = c.spacing, f0 = c.vs / (c.ppw * a), R = c.offset_wavelengths * c.ppw * a;
  Scene s;
  s.grid.spacing = a;
  s.grid.points = {1000, 1000, 1000};
  s.time.duration = 1;
  RegionSpec region;
  region.medium = isotropic(c.vp, c.vs, c.rho);
  s.regions.push_back(region);
  SourceSpec src;
  src.f0 = f0;
  src.t0 = 1.2 / f0;
  src.position = {5000, 5000, 5000};
  s.sources.push_back(src);
  for (const auto &d :
       std::vector<std::array<double, 3>>{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {2, 0, 1}}) {
    const std::array<int, 3> o = site_offset_along(d, R / a);
    ReceiverSpec rec;
    rec.position = {5000 + o[0] * a, 5000 + o[1] * a, 5000 + o[2] * a};
    s.receivers.push_back(rec);
  }
  const TimeStep t = plan_time_step(PlanMedia(s), a, s.accuracy.target);
  REQUIRE(t.fraction > 0.5);
  const auto half = stokes_misfit<float, Kokkos::DefaultExecutionSpace>(c);
  c.dt_fraction = t.fraction;
  const auto planned = stokes_misfit<float, Kokkos::DefaultExecutionSpace>(c);
  INFO("misfit at 0.5 dt_max " << half.misfit << " (" << half.steps << " steps), at the planned "
                               << t.fraction << " dt_max " << planned.misfit << " ("
                               << planned.steps << " steps)");
  CHECK(planned.dt == Approx(t.dt).epsilon(1e-9));
  CHECK(planned.misfit <= half.misfit);
}

TEST_CASE("Igel-medium seismograms converge to the periodic-box continuum solution",
          "[accuracy][slow]") {
  // The triclinic tensor of the paper on a periodic box, against the exact
  // mode sum of the same box (tests/test_continuum.cpp checks that sum
  // against Stokes). Receivers 110 m (1.5 slowest-qS wavelengths at 20 Hz).
  ContinuumCase c;
  c.medium = igel1995(3000, 2400, VoigtOrder::Standard);
  c.spacing = 5;
  const auto coarse = continuum_misfit<double, Kokkos::DefaultExecutionSpace>(c);
  c.spacing = 2.5;
  const auto fine = continuum_misfit<double, Kokkos::DefaultExecutionSpace>(c);
  INFO("misfit at " << coarse.ppw << " ppw " << coarse.misfit << ", at " << fine.ppw << " ppw "
                    << fine.misfit << " (" << fine.modes << " modes)");
  // Points per wavelength count the slowest qS direction (729 m/s; the mean
  // qS2 speed is 1733 m/s). Measured 0.234 and 0.079: order 1.6 here, not yet
  // the asymptotic 2 that the isotropic medium shows through the same
  // pipeline (perf/RESULTS.md has the finer spacings).
  CHECK(fine.misfit < 0.1);
  CHECK(coarse.misfit / fine.misfit > 2.5);
  CHECK(coarse.misfit / fine.misfit < 6.0);
}
