// The accuracy planner against independent references: quadrature of the
// Ricker, closed-form VTI velocities, the verify library's lattice dispersion
// (a secant on D(k), another code path) and the certificate's phase errors.
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/scene/source.hpp"
#include "dlm/verify/group_velocity.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace dlm;

TEST_CASE("the Ricker band edge is where its spectrum falls to the fraction", "[plan]") {
  for (double r : {0.1, 0.05, 0.01, 1e-3}) {
    const double x = ricker_band_edge(r), f0 = 17.0;
    INFO("fraction " << r);
    CHECK(x > 1.0);
    CHECK(ricker_spectrum(2 * M_PI * x * f0, f0) / ricker_spectrum(2 * M_PI * f0, f0) ==
          Approx(r).epsilon(1e-10));
  }
  CHECK(ricker_band_edge(kBandFraction) == Approx(2.77).margin(0.01));
}

TEST_CASE("the Ricker shift misfit matches a quadrature in time", "[plan]") {
  const double f0 = 20.0, t0 = 0.1;
  for (double tau : {1e-4, 2e-3, 8e-3, 0.02, 0.05}) {
    // Trapezoid on a fine grid over the whole support.
    double num = 0, den = 0;
    const double h = 1e-5;
    for (double t = -0.2; t < 0.6; t += h) {
      const double w = ricker(t, f0, t0), ws = ricker(t - tau, f0, t0);
      num += (ws - w) * (ws - w);
      den += w * w;
    }
    INFO("tau " << tau);
    CHECK(ricker_shift_misfit(f0, tau) == Approx(std::sqrt(num / den)).epsilon(1e-6));
    // The spectral form on the band's grid, with phi = omega tau.
    SourceSpec src;
    src.f0 = f0;
    const SourceBand b = source_band(src);
    std::vector<double> phase;
    for (double w : b.omega)
      phase.push_back(w * tau);
    CHECK(spectral_misfit(b.power, phase) == Approx(std::sqrt(num / den)).epsilon(1e-4));
  }
}

TEST_CASE("a file wavelet's band is read from its spectrum", "[plan]") {
  // A sampled Ricker: the same peak and band edge as the analytic one.
  SourceSpec src;
  src.wavelet = SourceSpec::Wavelet::File;
  const double f0 = 25.0;
  for (int s = 0; s <= 2000; ++s) {
    src.file_t.push_back(s * 2e-4);
    src.file_v.push_back(ricker(s * 2e-4, f0, 0.08));
  }
  const SourceBand b = source_band(src);
  CHECK(b.wavelet == "file");
  // The grid's resolution is the Nyquist frequency / 400 = 6.25 Hz.
  CHECK(b.f_peak == Approx(f0).margin(6.3));
  CHECK(b.f_max == Approx(ricker_band_edge(kBandFraction) * f0).margin(6.3));
}

// Thomsen VTI: qSV and qP from the closed form for C11, C33, C13, C44.
double vti_sv(double vp0, double vs0, double rho, double eps, double delta, double theta) {
  const double c33 = rho * vp0 * vp0, c44 = rho * vs0 * vs0, c11 = c33 * (1 + 2 * eps);
  const double c13 = std::sqrt((c33 - c44) * (c33 * (1 + 2 * delta) - c44)) - c44;
  const double s2 = std::pow(std::sin(theta), 2), c2 = 1 - s2;
  const double root = std::sqrt(std::pow((c11 - c44) * s2 - (c33 - c44) * c2, 2) +
                                4 * std::pow(c13 + c44, 2) * s2 * c2);
  return std::sqrt(0.5 * ((c11 + c44) * s2 + (c33 + c44) * c2 - root) / rho);
}

TEST_CASE("the slowest wave: vs for isotropic media, the closed form for VTI", "[plan]") {
  const SlowestWave iso = slowest_wave(isotropic(3000, 1700, 2400));
  CHECK(iso.velocity == Approx(1700).epsilon(1e-12));
  CHECK(iso.sheet == 0);
  // epsilon < delta: qSV dips below vs0 off the axis (negative anellipticity).
  const double vp0 = 3000, vs0 = 1500, rho = 2200, eps = 0.05, delta = 0.25;
  double vmin = INFINITY, theta_min = 0;
  for (int i = 0; i <= 200000; ++i) {
    const double th = 0.5 * M_PI * i / 200000;
    const double v = vti_sv(vp0, vs0, rho, eps, delta, th);
    if (v < vmin)
      vmin = v, theta_min = th;
  }
  REQUIRE(vmin < 0.97 * vs0);
  for (double tilt : {0.0, 30.0}) {
    const SlowestWave w = slowest_wave(vti_thomsen(vp0, vs0, rho, eps, delta, 0.1, tilt));
    INFO("tilt " << tilt);
    CHECK(w.velocity == Approx(vmin).epsilon(1e-9));
    // Its angle from the (tilted) symmetry axis.
    const double t = tilt * M_PI / 180;
    const Vec3 axis(std::sin(t), 0, std::cos(t));
    CHECK(std::acos(std::abs(w.direction.dot(axis))) == Approx(theta_min).margin(2e-3));
  }
}

TEST_CASE("directional dispersion matches the verify library's lattice waves", "[plan]") {
  const double a = 5.0;
  for (const Medium &m : {isotropic(3000, 1700, 2400), igel1995(3000, 2400, VoigtOrder::Standard),
                          vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30.0)}) {
    // dt tiny: the semi-discrete lattice.
    const LatticeDispersion lattice(m, a, 1e-9);
    for (const Vec3 &n : sphere_directions(7)) {
      const DirectionalDispersion table(m, n);
      for (int q = 0; q < 3; ++q)
        for (double ppw : {20.0, 8.0, 5.0}) {
          const double v = christoffel_velocities(m, n)[q];
          const double omega = 2 * M_PI * v / (ppw * a);
          const double vl = lattice.phase_velocity(n, q, omega);
          if (vl == 0)
            continue;
          const double x = omega * a / v;
          INFO(m.label << " sheet " << q << " ppw " << ppw);
          CHECK(table.velocity(q) == Approx(v).epsilon(1e-12));
          CHECK(table.phase_error(q, x) == Approx(vl / v - 1).margin(2e-4));
          // Group velocity d omega / dk along n by differences of k(omega).
          const double dw = 1e-3 * omega;
          const double kp = (omega + dw) / lattice.phase_velocity(n, q, omega + dw);
          const double km = (omega - dw) / lattice.phase_velocity(n, q, omega - dw);
          CHECK(table.group_error(q, x) == Approx(2 * dw / (kp - km) / v - 1).margin(2e-3));
        }
    }
  }
}

TEST_CASE("phase errors: sign and size of the certificate's, and Verlet's", "[plan]") {
  // Isotropic qP at 10 points per wavelength: the certificate's range over directions.
  const Medium m = isotropic(3000, 1732, 2400);
  const StiffnessInversion inv(5.0);
  const PhaseError pe = phase_error(m, inv, inv.solve(m), 10.0, 400);
  for (const Vec3 &n : sphere_directions(40)) {
    const DirectionalDispersion t(m, n);
    // At fixed wavenumber 2 pi / 10: x = kappa (1 + err).
    const double kappa = 2 * M_PI / 10, e0 = t.phase_error(2, kappa);
    const double e = t.phase_error(2, kappa * (1 + e0));
    CHECK(e < 0);
    CHECK(e >= pe.min[2] - 1e-4);
    CHECK(e <= pe.max[2] + 1e-4);
  }
  // Verlet runs fast by (omega dt)^2 / 24 to leading order.
  for (double wdt : {0.01, 0.1, 0.3})
    CHECK(verlet_phase_error(wdt / (2 * M_PI), 1.0) ==
          Approx(wdt * wdt / 24 * (1 + wdt * wdt * 7 / 240)).epsilon(1e-4));
  CHECK(std::isnan(verlet_phase_error(0.5, 1.0)));
}

namespace {
Scene iso_scene(double spacing, double f0, double R) {
  Scene s;
  s.grid.spacing = spacing;
  s.grid.points = {400, 400, 400};
  // The faces' echoes (over 1200 m of path from x = 500) arrive after 0.3 s:
  // these scenes predict the dispersion term alone.
  s.time.duration = 0.3;
  RegionSpec r;
  r.medium = isotropic(3000, 1700, 2400);
  s.regions.push_back(r);
  SourceSpec src;
  src.position = {500, 500, 500};
  src.direction = {0, 0, 1};
  src.f0 = f0;
  s.sources.push_back(src);
  ReceiverSpec rec;
  rec.name = "x";
  rec.position = {500 + R, 500, 500};
  s.receivers.push_back(rec);
  return s;
}
} // namespace

TEST_CASE("a receiver's predicted misfit is the spectral misfit of the lattice's own waves",
          "[plan]") {
  // Reference: the verify library's LatticeDispersion (Verlet included) and
  // its Ricker spectrum, Simpson's rule, a force along z seen along x (pure S).
  const double a = 8.5, f0 = 20, R = 127.5;
  Scene s = iso_scene(a, f0, R);
  s.time.dt_fraction = 0.5; // the dt this check was written at
  const PlanMedia media(s);
  const double dt = plan_time_step(media, a, s.accuracy.target).dt;
  CHECK(dt == Approx(0.5 * 1.069 * a / 3000).epsilon(1e-3));
  const AccuracyPlan plan = plan_accuracy(media, a, dt);
  REQUIRE(plan.receivers.size() == 1);
  const LatticeDispersion lattice(s.regions[0].medium, a, dt);
  const int n = 2000;
  const double wmax = 2 * M_PI * 4.5 * f0, h = wmax / n;
  double num = 0, den = 0;
  for (int i = 1; i < n; ++i) {
    const double w = i * h, p = std::pow(ricker_spectrum(w, f0), 2) * (i % 2 ? 4 : 2);
    // Both S sheets carry the wave along x (force along z): sheet 1 is the one polarised in z
    // for this lattice direction, but both are equal along [100] by symmetry.
    const double vl = lattice.phase_velocity(Vec3::UnitX(), 0, w);
    const double phi = vl > 0 ? w * R * (1 / vl - 1 / 1700.0) : NAN;
    num += p * (std::isnan(phi) ? 1 : 2 - 2 * std::cos(phi));
    den += p;
  }
  const ReceiverAccuracy &r = plan.receivers[0];
  CHECK(r.predicted_misfit == Approx(std::sqrt(num / den)).epsilon(2e-3));
  CHECK(r.distance_m == Approx(R));
  CHECK(r.points_per_wavelength == Approx(1700 / (ricker_band_edge(kBandFraction) * f0 * a)));
  CHECK(plan.predicted_misfit == r.predicted_misfit);
  // The medium line: vs, its points per wavelength at f_max.
  REQUIRE(plan.media.size() == 1);
  CHECK(plan.media[0].slowest.velocity == Approx(1700));
  CHECK(plan.sources[0].dt_samples);
}

TEST_CASE("the predicted misfit falls as a^2 and the recommended spacing meets the target",
          "[plan]") {
  const Scene s = iso_scene(4, 20, 200);
  const PlanMedia media(s);
  {
    // Second order in space and time (dt follows a): a quarter of the misfit at half the
    // spacing, at the dt_fraction this check was written at.
    Scene half = s;
    half.time.dt_fraction = 0.5;
    const PlanMedia m(half);
    const double goal = s.accuracy.target;
    const double m4 = plan_accuracy(m, 4, plan_time_step(m, 4, goal).dt).predicted_misfit;
    const double m2 = plan_accuracy(m, 2, plan_time_step(m, 2, goal).dt).predicted_misfit;
    CHECK(m4 / m2 == Approx(4).epsilon(0.1));
  }
  // The recommended spacing with the planned time step.
  for (double target : {0.02, 0.05, 0.2}) {
    const double a = recommended_spacing(media, target);
    INFO("target " << target << ": a = " << a);
    CHECK(plan_accuracy(media, a, plan_time_step(media, a, target).dt).predicted_misfit <= target);
    CHECK(plan_accuracy(media, 1.02 * a, plan_time_step(media, 1.02 * a, target).dt)
              .predicted_misfit > target);
  }
}

TEST_CASE("the 400 Hz Ricker of issue 16 is reported unsampled", "[plan]") {
  const Scene s = iso_scene(5, 400, 100);
  const PlanMedia media(s);
  const TimeStep t = plan_time_step(media, 5, s.accuracy.target);
  const AccuracyPlan plan = plan_accuracy(media, 5, t.dt);
  CHECK_FALSE(plan.sources[0].dt_samples);
  CHECK(plan.media[0].ppw < 1.0);
  CHECK(plan.predicted_misfit > 0.9);
  // Every fraction misses the target: the largest whose prediction is within
  // kDtMisfitTie of the smallest, from the planner's predictions at each.
  std::vector<double> m;
  for (int i = 0; kDtMargin - i * kDtFractionStep > kDtFractionLowest - 1e-9; ++i)
    m.push_back(
        plan_accuracy(media, 5, (kDtMargin - i * kDtFractionStep) * t.limit).predicted_misfit);
  const double best = *std::min_element(m.begin(), m.end());
  std::size_t i = 0;
  while (!(m[i] <= best * (1 + kDtMisfitTie)))
    ++i;
  INFO("predictions from the margin down: " << Catch::Detail::stringify(m));
  CHECK(t.rule == TimeStep::Rule::Closest);
  CHECK(t.fraction == Approx(kDtMargin - double(i) * kDtFractionStep).epsilon(1e-12));
}

namespace {
const std::string kScene = R"(
[grid]
spacing = 5.0
extent = [100.0, 100.0, 100.0]
[time]
duration = 0.05
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1730.0
rho = 2400.0
[[source]]
position = [50.0, 50.0, 50.0]
f0 = 20.0
[boundary]
thickness = 5
)";
} // namespace

TEST_CASE("accuracy keys and grid.spacing = \"auto\" are read and checked", "[plan][scene]") {
  const Scene d = parse_scene(kScene, "t.toml");
  CHECK(d.accuracy.warn == 0.1);
  CHECK_FALSE(d.accuracy.require);
  CHECK(d.accuracy.target == 0.05);
  CHECK_FALSE(d.grid.spacing_auto);
  const Scene s =
      parse_scene(kScene + "[accuracy]\nwarn = 0.2\nrequire = 0.3\ntarget = 0.02\n", "t.toml");
  CHECK(s.accuracy.warn == 0.2);
  CHECK(*s.accuracy.require == 0.3);
  CHECK(s.accuracy.target == 0.02);
  for (const std::string bad : {"warn = -0.1", "require = 1.5", "target = 0", "warn = nan"}) {
    INFO(bad);
    CHECK_THROWS_WITH(parse_scene(kScene + "[accuracy]\n" + bad + "\n", "t.toml"),
                      Catch::Contains("accuracy." + bad.substr(0, bad.find(' '))) &&
                          Catch::Contains("allowed: a relative L2 misfit, a number in (0, 1]"));
  }
  CHECK_THROWS_WITH(parse_scene(kScene + "[accuracy]\ntarget = \"tight\"\n", "t.toml"),
                    Catch::Contains("accuracy.target: \"tight\" is a string"));
  CHECK_THROWS_WITH(parse_scene(kScene + "[accuracy]\ntarge = 0.1\n", "t.toml"),
                    Catch::Contains("did you mean accuracy.target?"));
  const Scene a = parse_scene(kScene, "t.toml", {"grid.spacing=\"auto\""});
  CHECK(a.grid.spacing_auto);
  CHECK(a.grid.spacing == Approx(100.0 / 256));
  CHECK_THROWS_WITH(
      parse_scene(kScene, "t.toml", {"grid.spacing=\"fine\""}),
      Catch::Contains("grid.spacing: \"fine\" is a string; allowed: a number (m) or \"auto\""));
  std::string points = kScene;
  points.replace(points.find("extent = [100.0, 100.0, 100.0]"), 30, "points = [20, 20, 20]");
  CHECK_THROWS_WITH(parse_scene(points, "t.toml", {"grid.spacing=\"auto\""}),
                    Catch::Contains("\"auto\" without grid.extent"));
}

// The planned time step (plan_time_step) against the lattice's own waves.
namespace {

// Reference misfit of the S wave polarised along z that a z force sends
// along n (n.z = 0) to distance R, from the dynamical matrix itself: by the
// lattice's mirror symmetry z -> -z, e_z is an eigenvector of D(k n), so a
// wave of frequency omega has D_zz(k n) = m (2/dt sin(omega dt / 2))^2
// (solved for k by bisection). Simpson's rule over the Ricker's spectrum.
double z_shear_misfit(const Medium &m, double a, double dt, const Vec3 &n, double R, double f0) {
  const StiffnessInversion inv(a);
  const Stencil st = build_stencil(inv.springs(), inv.solve(m));
  const double mass = m.rho * inv.springs().volume_per_particle(),
               vs = std::sqrt(m.C(3, 3) / m.rho);
  auto dzz = [&](double k) { return dynamical_matrix(st, a, k * n)(2, 2).real() / mass; };
  const double k_top = 0.8 * M_PI / a; // inside the zone along every n
  const int steps = 2000;
  const double wmax = 2 * M_PI * 4.5 * f0, h = wmax / steps;
  double num = 0, den = 0;
  for (int i = 1; i < steps; ++i) {
    const double w = i * h, p = std::pow(ricker_spectrum(w, f0), 2) * (i % 2 ? 4 : 2);
    const double W2 = std::pow(2 / dt * std::sin(w * dt / 2), 2);
    double phi = NAN;
    if (w * dt < M_PI && W2 < dzz(k_top)) {
      double lo = 0, hi = k_top;
      for (int it = 0; it < 100; ++it)
        (dzz(0.5 * (lo + hi)) < W2 ? lo : hi) = 0.5 * (lo + hi);
      phi = R * (0.5 * (lo + hi) - w / vs); // omega R (1 / v_lattice - 1 / vs)
    }
    num += p * (std::isnan(phi) ? 1 : 2 - 2 * std::cos(phi));
    den += p;
  }
  return std::sqrt(num / den);
}

std::vector<double> candidate_fractions() {
  std::vector<double> f;
  for (int i = 0; kDtMargin - i * kDtFractionStep > kDtFractionLowest - 1e-9; ++i)
    f.push_back(kDtMargin - i * kDtFractionStep);
  return f;
}

// dt_max of vp 3000, vs 1700 at spacing a: the certified Courant number
// vp dt_max / a = 1.069 (perf/RESULTS.md, the stability runs' dt group).
double iso_dt_max(double a) { return 1.069 * a / 3000; }

} // namespace

TEST_CASE("the planned time step: the margin where the plan meets the target there", "[plan][dt]") {
  const double a = 3, f0 = 20, R = 150;
  const Scene s = iso_scene(a, f0, R); // a z force seen along x: S polarised along z
  REQUIRE_FALSE(s.time.dt);
  REQUIRE_FALSE(s.time.dt_fraction);
  const double target = s.accuracy.target;
  const double m =
      z_shear_misfit(s.regions[0].medium, a, kDtMargin * iso_dt_max(a), Vec3::UnitX(), R, f0);
  INFO("reference misfit at the margin " << m);
  REQUIRE(m < 0.8 * target);
  const PlanMedia media(s);
  const TimeStep t = plan_time_step(media, a, target);
  CHECK(t.rule == TimeStep::Rule::Planned);
  CHECK(t.dt == Approx(kDtMargin * iso_dt_max(a)).epsilon(1e-3));
  CHECK(t.fraction == Approx(kDtMargin).epsilon(1e-12));
  // The planner's tables hold the lattice's phase error to about 2e-4 (above).
  CHECK(t.predicted_misfit == Approx(m).epsilon(0.02));
  CHECK_THAT(describe_time_step(t), Catch::Contains("0.900 of the stability limit") &&
                                        Catch::Contains("the certified dt_max") &&
                                        Catch::Contains("planned"));
}

TEST_CASE("the planned time step: the largest candidate that meets the target", "[plan][dt]") {
  // A z force seen along [110] in the xy plane: the lattice hardly delays
  // that S wave, so Verlet's error (too fast) dominates and the misfit
  // grows with dt from 0.3 dt_max on.
  const double a = 4, f0 = 20, R = 200;
  Scene s = iso_scene(a, f0, R);
  const Vec3 n = Vec3(1, 1, 0).normalized();
  s.receivers[0].position = {500 + R * n[0], 500 + R * n[1], 500};
  const std::vector<double> f = candidate_fractions();
  std::vector<double> ref;
  for (double x : f)
    ref.push_back(z_shear_misfit(s.regions[0].medium, a, x * iso_dt_max(a), n, R, f0));
  // The target between the references at 0.55 and 0.60: then 0.55 is the
  // largest candidate that meets it.
  const auto at = [&](double x) {
    return ref[std::size_t(std::lround((kDtMargin - x) / kDtFractionStep))];
  };
  const double target = std::sqrt(at(0.55) * at(0.60));
  for (std::size_t i = 0; i < f.size(); ++i) {
    INFO("fraction " << f[i] << " reference misfit " << ref[i] << " target " << target);
    CHECK((ref[i] <= target) == (f[i] < 0.575));
  }
  REQUIRE(at(0.60) > 1.1 * at(0.55));
  const PlanMedia media(s);
  const TimeStep t = plan_time_step(media, a, target);
  CHECK(t.rule == TimeStep::Rule::Planned);
  CHECK(t.fraction == Approx(0.55).epsilon(1e-12));
  CHECK(t.dt == Approx(0.55 * iso_dt_max(a)).epsilon(1e-3));
  // The planner's own prediction at the chosen and the next candidate.
  CHECK(plan_accuracy(media, a, t.dt).predicted_misfit <= target);
  CHECK(plan_accuracy(media, a, 0.60 * t.limit).predicted_misfit > target);
  CHECK(t.predicted_misfit == Approx(at(0.55)).epsilon(5e-3));

  // A target no candidate meets: the one with the smallest misfit (no other within
  // kDtMisfitTie of it here).
  const std::size_t best = std::size_t(std::min_element(ref.begin(), ref.end()) - ref.begin());
  INFO("smallest reference misfit " << ref[best] << " at " << f[best]);
  for (std::size_t i = 0; i < ref.size(); ++i)
    CHECK((i == best) == (ref[i] <= 1.05 * ref[best]));
  const TimeStep c = plan_time_step(media, a, 0.1 * ref[best]);
  CHECK(c.rule == TimeStep::Rule::Closest);
  CHECK(c.fraction == Approx(f[best]).epsilon(1e-12));
  CHECK(c.predicted_misfit == Approx(ref[best]).epsilon(0.05));
  CHECK_THAT(describe_time_step(c), Catch::Contains("no fraction in 0.30-0.90"));
}

TEST_CASE("time.dt and time.dt_fraction override the planned time step", "[plan][dt]") {
  const double a = 4;
  Scene s = iso_scene(a, 20, 200);
  s.time.dt_fraction = 0.5;
  {
    const PlanMedia media(s);
    const TimeStep t = plan_time_step(media, a, s.accuracy.target);
    CHECK(t.rule == TimeStep::Rule::Fraction);
    CHECK(t.dt == Approx(0.5 * iso_dt_max(a)).epsilon(1e-3));
    CHECK(t.fraction == 0.5);
    CHECK_THAT(describe_time_step(t), Catch::Contains("time.dt_fraction given"));
    // Under a lower (assembled operator's) limit: the fraction of that one.
    const PlanMedia het(s, {0.4 * iso_dt_max(a), true});
    const TimeStep h = plan_time_step(het, a, s.accuracy.target);
    CHECK(h.dt == Approx(0.5 * 0.4 * iso_dt_max(a)).epsilon(1e-3));
    CHECK_THAT(describe_time_step(h), Catch::Contains("the assembled operator's limit"));
    // Unplanned, the margin of that limit.
    s.time.dt_fraction.reset();
    const TimeStep p = plan_time_step(PlanMedia(s, {0.4 * iso_dt_max(a), true}), a, 0.5);
    CHECK(p.dt == Approx(kDtMargin * 0.4 * iso_dt_max(a)).epsilon(1e-3));
  }
  s.time.dt = 1e-4;
  s.time.dt_fraction = 0.7; // dt wins
  const PlanMedia media(s);
  const TimeStep t = plan_time_step(media, a, s.accuracy.target);
  CHECK(t.rule == TimeStep::Rule::Given);
  CHECK(t.dt == 1e-4);
  CHECK(t.fraction == Approx(1e-4 / iso_dt_max(a)).epsilon(1e-3));
  CHECK_THAT(describe_time_step(t), Catch::Contains("time.dt given"));
  // At a spacing whose limit lies below time.dt (a trade-off row): the fraction.
  const TimeStep fine = plan_time_step(media, 0.1, s.accuracy.target);
  CHECK(fine.rule == TimeStep::Rule::Fraction);
  CHECK(fine.dt == Approx(0.7 * iso_dt_max(0.1)).epsilon(1e-3));
}
