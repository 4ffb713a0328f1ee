// Group velocity, the ray -> phase-direction inverse problem, the picker, and
// qP / qS1 arrivals of a point force on the lattice in the Igel (1995)
// medium, each against an independent reference (issue #5).
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/verify/group_velocity.hpp"
#include "dlm/verify/reference.hpp"
#include "dlm/verify/verify.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace dlm;

namespace {

// omega(k) = |k| v_sheet(k / |k|): its gradient is the group velocity.
double omega(const Medium &m, const Vec3 &k, int sheet) {
  return k.norm() * christoffel_velocities(m, k)[sheet];
}

// Dawson's integral D(x) = exp(-x^2) int_0^x exp(t^2) dt by Simpson's rule.
double dawson(double x) {
  const int n = 4000;
  const double h = x / n;
  double s = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = i * h;
    s += (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2)) * std::exp(t * t - x * x);
  }
  return s * h / 3;
}

// Directions away from degeneracies, where v_g is smooth in n.
std::vector<Vec3> regular_directions(const Medium &m, int sheet, int count) {
  std::vector<Vec3> out;
  for (const Vec3 &n : sphere_directions(97))
    if (int(out.size()) < count && plane_wave(m, n, sheet).gap > 0.05)
      out.push_back(n);
  return out;
}

} // namespace

TEST_CASE("isotropic group velocity is the phase velocity along n", "[arrivals]") {
  const Medium m = isotropic(3000, 1700, 2400);
  for (const Vec3 &n : sphere_directions(7))
    for (int s = 0; s < 3; ++s) {
      const PlaneWave w = plane_wave(m, n, s);
      CHECK(w.v == Approx(s == kQP ? 3000 : 1700).epsilon(1e-12));
      CHECK((w.vg - w.v * n).norm() < 1e-9 * w.v);
    }
  // The inverse problem: one phase direction, n = d, with the isotropic
  // far-field amplitude 1 / (4 pi rho v^2) and no phase turn.
  const RaySolver rays(m, RayOptions{4000});
  const Vec3 d = Vec3(1, 2, -2).normalized();
  for (int s : {kQS1, kQP}) {
    const RaySheet r = rays.solve(d, s);
    const double v = s == kQP ? 3000 : 1700;
    REQUIRE(r.arrivals.size() == 1);
    CHECK((r.arrivals[0].wave.n - d).norm() < 1e-9);
    CHECK(r.arrivals[0].slowness == Approx(1 / v).epsilon(1e-12));
    CHECK(r.arrivals[0].quarter_turns == 0);
    CHECK(r.arrivals[0].amplitude == Approx(1 / (4 * M_PI * 2400 * v * v)).epsilon(1e-6));
  }
}

TEST_CASE("Igel group velocity is the gradient of omega(k), and v_g . n = v", "[arrivals]") {
  const Medium m = igel1995(3000, 2400, VoigtOrder::Standard);
  int checked = 0;
  for (int s = 0; s < 3; ++s)
    for (const Vec3 &n : regular_directions(m, s, 8)) {
      const PlaneWave w = plane_wave(m, n, s);
      const double k = 1e-2, h = 1e-6 * k; // 1/m; central differences in k
      Vec3 grad;
      for (int q = 0; q < 3; ++q) {
        Vec3 kp = k * n, km = k * n;
        kp[q] += h;
        km[q] -= h;
        grad[q] = (omega(m, kp, s) - omega(m, km, s)) / (2 * h);
      }
      INFO(sheet_name(s) << " n = " << n.transpose());
      CHECK((w.vg - grad).norm() < 1e-6 * w.v);
      CHECK(w.vg.dot(n) == Approx(w.v).epsilon(1e-12));
      ++checked;
    }
  CHECK(checked == 24);
}

TEST_CASE("VTI SH group velocity is the Thomsen ellipse", "[arrivals]") {
  // epsilon = delta keeps SV at vs0 in every direction, so SH (faster off the
  // axis) is qS1. SH phase: v^2 = vs0^2 (1 + 2 gamma sin^2 theta); its wave
  // surface is the ellipse with semi-axes A = vs0 sqrt(1 + 2 gamma) across the
  // axis and B = vs0 along it, reached at ray angle psi, tan psi = (A/B)^2 tan theta.
  const double vs0 = 1700, gamma = 0.3, tilt = 30, azimuth = 40;
  const Medium m = vti_thomsen(3000, vs0, 2400, 0.2, 0.2, gamma, tilt, azimuth);
  const Mat3 Rot = (Eigen::AngleAxisd(azimuth * M_PI / 180, Vec3::UnitZ()) *
                    Eigen::AngleAxisd(tilt * M_PI / 180, Vec3::UnitY()))
                       .toRotationMatrix();
  const Vec3 axis = Rot * Vec3::UnitZ();
  const double A = vs0 * std::sqrt(1 + 2 * gamma), B = vs0;
  const RaySolver rays(m, RayOptions{8000});
  for (double theta_deg : {20.0, 45.0, 70.0, 90.0})
    for (double phi_deg : {0.0, 130.0}) {
      const double th = theta_deg * M_PI / 180, ph = phi_deg * M_PI / 180;
      const Vec3 n =
          Rot * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      const PlaneWave w = plane_wave(m, n, kQS1);
      INFO("theta " << theta_deg << " phi " << phi_deg);
      CHECK(w.v == Approx(vs0 * std::sqrt(1 + 2 * gamma * std::sin(th) * std::sin(th))));
      CHECK(std::abs(w.e.dot(axis.cross(n).normalized())) == Approx(1.0).epsilon(1e-9)); // SH
      const double psi = std::atan2((A * A) / (B * B) * std::sin(th), std::cos(th));
      const double V =
          1 / std::sqrt(std::pow(std::sin(psi) / A, 2) + std::pow(std::cos(psi) / B, 2));
      CHECK(std::acos(std::min(1.0, w.vg.normalized().dot(axis))) == Approx(psi).epsilon(1e-9));
      CHECK(w.vg.norm() == Approx(V).epsilon(1e-9));
      // Inverse: the ray along v_g leads back to n, at slowness 1 / V.
      const RaySheet r = rays.solve(w.vg, kQS1);
      REQUIRE(r.arrivals.size() == 1);
      CHECK((r.arrivals[0].wave.n - n).norm() < 1e-8);
      CHECK(r.arrivals[0].slowness == Approx(1 / V).epsilon(1e-10));
    }
}

TEST_CASE("the ray solver inverts the group-velocity map of the Igel medium", "[arrivals]") {
  const Medium m = igel1995(3000, 2400, VoigtOrder::Standard);
  const RaySolver rays(m);
  for (int s = 0; s < 3; ++s)
    for (const Vec3 &n : regular_directions(m, s, 5)) {
      const PlaneWave w = plane_wave(m, n, s);
      const RaySheet r = rays.solve(w.vg, s);
      INFO(sheet_name(s) << " n = " << n.transpose() << ": " << r.arrivals.size() << " found");
      bool found = false;
      for (const RayArrival &a : r.arrivals) {
        // Every solution radiates along d, and delay = 1/|v_g| (v_g . n = v).
        CHECK(a.wave.vg.normalized().dot(w.vg.normalized()) > 1 - 1e-12);
        CHECK(a.slowness == Approx(1 / a.wave.vg.norm()).epsilon(1e-9));
        found = found || (a.wave.n - n).norm() < 1e-7;
      }
      CHECK(found);
    }
}

TEST_CASE("the turned Ricker: its spectrum, and the Hilbert transform by Dawson's integral",
          "[arrivals]") {
  const double f0 = 20, t0 = 0.06, b = M_PI * f0;
  for (double t : {0.02, 0.05, 0.06, 0.064, 0.09}) {
    // ricker = 1/pi int_0^inf F(w) cos(w (t - t0)) dw, Simpson in the test.
    const int n = 6000;
    const double wmax = 12 * b, h = wmax / n;
    double s = 0;
    for (int k = 0; k <= n; ++k)
      s += (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2)) * ricker_spectrum(k * h, f0) *
           std::cos(k * h * (t - t0));
    CHECK(s * h / 3 / M_PI == Approx(ricker(t, f0, t0)).margin(1e-10));
    CHECK(turned_ricker(t, f0, t0, 0) == Approx(ricker(t, f0, t0)).margin(1e-15));
    CHECK(turned_ricker(t, f0, t0, 2) == Approx(-ricker(t, f0, t0)).margin(1e-15));
    // H[exp(-x^2)] = 2/sqrt(pi) D(x), and ricker = -1/(2 b^2) d^2/dtau^2 exp(-b^2 tau^2):
    // H[ricker] = (2x - (4x^2 - 2) D(x)) / sqrt(pi), x = b (t - t0).
    const double x = b * (t - t0);
    const double hilbert = (2 * x - (4 * x * x - 2) * dawson(x)) / std::sqrt(M_PI);
    CHECK(turned_ricker(t, f0, t0, 1) == Approx(hilbert).margin(1e-9));
  }
}

TEST_CASE("the picker recovers a shifted, turned wavelet and the Stokes travel times",
          "[arrivals]") {
  const double f0 = 25, t0 = 1.2 / f0, dt = 1.25e-3;
  for (int q = 0; q < 3; ++q)
    for (double lag : {0.1003, 0.21337}) {
      std::vector<double> trace(400);
      for (int s = 0; s < 400; ++s)
        trace[s] = 3.7 * turned_ricker(s * dt - lag, f0, t0, q);
      const Pick p = pick_arrival(trace, dt, f0, t0, q, lag + 0.2 / f0, 0.3 / f0);
      REQUIRE(p.ok);
      CHECK(p.lag == Approx(lag).margin(5e-3 * dt)); // parabola through 3 lags
    }
  // Stokes at 5 and 10 S wavelengths: the near field biases the pick as
  // 1/(k R)^2, so doubling R must cut the error about fourfold.
  const double vp = 3600, vs = 2000;
  double worst[2][2] = {{0, 0}, {0, 0}};
  for (int i = 0; i < 2; ++i) {
    std::vector<Vec3> x;
    for (const Vec3 &d : sphere_directions(6))
      x.push_back((i == 0 ? 5 : 10) * vs / f0 * d);
    const auto e = stokes_pick_errors(vp, vs, 2400, x, f0, t0, dt, 0.3 / f0);
    for (std::size_t r = 0; r < x.size(); ++r) {
      worst[i][0] = std::max(worst[i][0], std::abs(e.p[r]));
      worst[i][1] = std::max(worst[i][1], std::abs(e.s[r]));
    }
  }
  INFO("P " << worst[0][0] << " -> " << worst[1][0] << ", S " << worst[0][1] << " -> "
            << worst[1][1]);
  CHECK(worst[0][0] < 6e-3); // 2.8 P wavelengths
  CHECK(worst[0][1] < 1e-3);
  CHECK(worst[0][0] / worst[1][0] > 3.0);
  CHECK(worst[0][1] / worst[1][1] > 3.0);
}

TEST_CASE("the lattice's phase velocity solves D(k) for the Verlet frequency", "[arrivals]") {
  const Medium m = igel1995(3000, 2400, VoigtOrder::Standard);
  const double a = 10;
  const StiffnessInversion inv(a);
  const Coefficients c = inv.solve(m);
  const Stencil st = build_stencil(inv.springs(), c);
  const double mass = m.rho * inv.springs().volume_per_particle();
  // With a tiny dt this is phase_error's number at the same wavelength.
  const LatticeDispersion fine(m, a, 1e-7), coarse(m, a, 1.2e-3);
  for (const Vec3 &n : sphere_directions(5))
    for (int s = 0; s < 3; ++s) {
      const double v = christoffel_velocities(m, n)[s], omega = 2 * M_PI * v / (10 * a);
      const double vl = coarse.phase_velocity(n, s, omega);
      const double k = omega / vl;
      CHECK(std::sqrt(dynamical_eigenvalues(st, a, k * n)[s] / mass) ==
            Approx(2 / 1.2e-3 * std::sin(0.5 * omega * 1.2e-3)).epsilon(1e-9));
      // 10 points per wavelength: D(k) at k = 2 pi / (10 a) along n.
      const double kk = 2 * M_PI / (10 * a);
      const double ref = std::sqrt(dynamical_eigenvalues(st, a, kk * n)[s] / mass) / kk;
      const double vf = fine.phase_velocity(n, s, ref * kk);
      CHECK(vf == Approx(ref).epsilon(1e-9));
    }
}

TEST_CASE("the plane-wave sum is the Stokes solution in an isotropic medium", "[arrivals]") {
  const double vp = 3600, vs = 2000, rho = 2400, f0 = 12.5, t0 = 1.2 / f0, dt = 1.25e-3;
  const PlaneWaveGreen G(isotropic(vp, vs, rho), 1000000);
  auto force = [&](double t) { return ricker(t, f0, t0); };
  for (const Vec3 &d : {Vec3(1, 0, 0), Vec3(0.3, -0.5, 0.8).normalized()}) {
    const Vec3 x = 800 * d, F = Vec3(0.2, 0.9, -0.4).normalized(),
               p = Vec3(0.7, 0.1, 0.7).normalized();
    const int last = int((800 / vs + t0 + 2 / f0) / dt);
    const auto u = G.response(x, p, F, f0, t0, dt, 0, last);
    double err = 0, peak = 0;
    for (int s = 0; s < last; ++s) {
      const auto us = stokes_point_force({x[0], x[1], x[2]}, {F[0], F[1], F[2]}, vp, vs, rho, force,
                                         s * dt, 2000);
      const double ref = p.dot(Vec3(us[0], us[1], us[2]));
      err = std::max(err, std::abs(u[s] - ref));
      peak = std::max(peak, std::abs(ref));
    }
    // Near field included; the residue is the quadrature of the n.x = 0 edge
    // while the source acts (before any arrival).
    CHECK(err < 3e-3 * peak);
  }
}

TEST_CASE("far away the exact response is the far-field model: amplitude, KMAH turn, time",
          "[arrivals]") {
  // 20 wavelengths from the source, the plane-wave sum (Christoffel
  // eigenvectors only) and the stationary-phase model (group velocity,
  // Hessian, its signature) must agree on isolated arrivals, including the
  // Hilbert-turned pulses of saddle points.
  const Medium m = igel1995(3000, 2400, VoigtOrder::Standard);
  const double f0 = 25, t0 = 1.2 / f0, dt = 1.25e-3, R = 20 * 2000 / f0;
  const RaySolver rays(m);
  const LatticeDispersion lattice(m, 10, dt);
  const PlaneWaveGreen G(m, 2000000);
  ArrivalOptions opt;
  opt.f0 = f0;
  opt.t0 = t0;
  opt.dt = dt;
  opt.isolated_branches = true;
  int saddles = 0, convex = 0;
  for (const Vec3 &d : sphere_directions(60))
    for (const SheetPrediction &p : predict_arrivals(rays, lattice, R * d, Vec3::Zero(), opt)) {
      // Isolated: no other ray, caustic or singular point of any sheet
      // arrives in the window.
      if (p.rays.arrivals.empty() || !p.excluded.empty() || p.rays.arrivals[0].wave.gap < 0.15 ||
          std::abs(p.interference) > 1e-4 || !p.caustic.empty() || p.quarter_turns == 2)
        continue;
      const int last = p.model_first + int(p.model_continuum.size());
      const auto u = G.response(p.x, p.projection, p.force, f0, t0, dt, p.model_first, last);
      double uu = 0, mm = 0, um = 0;
      for (std::size_t q = 0; q < p.model_continuum.size(); ++q) {
        const double a = u[p.model_first + q], b = p.model_continuum[q];
        uu += a * a;
        mm += b * b;
        um += a * b;
      }
      INFO(sheet_name(p.sheet) << " d = " << d.transpose() << ", " << p.rays.arrivals.size()
                               << " branches, turn " << p.quarter_turns);
      CHECK(um / std::sqrt(uu * mm) > 0.995);
      CHECK(um / mm == Approx(1.0).margin(0.05));
      const Pick right = pick_arrival(u, dt, f0, t0, p.quarter_turns, p.t_continuum, 0.3 / f0);
      REQUIRE(right.ok);
      CHECK(right.lag / p.t_continuum - 1 == Approx(0).margin(1e-3));
      if (p.quarter_turns == 1) {
        // The opposite turn (-Hilbert) does not fit.
        const Pick wrong = pick_arrival(u, dt, f0, t0, 3, p.t_continuum, 0.3 / f0);
        CHECK((!wrong.ok || std::abs(wrong.lag / p.t_continuum - 1) > 0.01));
        ++saddles;
      } else {
        ++convex;
      }
    }
  CHECK(saddles >= 3);
  CHECK(convex >= 3);
}

TEST_CASE("Igel qP and qS1 arrivals on the lattice: R/|v_g| plus the lattice's own dispersion",
          "[arrivals][lattice][slow]") {
  // 8 points per 2000 m/s wavelength (coarse, to stay fast: the lattice's
  // own delay is then 1-3 % for qP, ~5 % for qS1), receivers 5 such
  // wavelengths away on sites, one run with the force along (1, 1, 1): each
  // wave is picked on the projection on its own polarisation e.
  const Medium med = igel1995(3000, 2400, VoigtOrder::Standard);
  const double a = 10, vref = 2000, f0 = vref / (8 * a), t0 = 1.2 / f0, R = 5 * vref / f0;
  const StiffnessInversion inv(a);
  const auto cert = certify(med, inv, inv.solve(med));
  const double dt = 0.5 * cert.dt_max, v_max = 1.02 * max_qp_velocity(med);
  const RaySolver rays(med);
  const LatticeDispersion lattice(med, a, dt);
  const PlaneWaveGreen exact(med, 500000);
  ArrivalOptions opt;
  opt.f0 = f0;
  opt.t0 = t0;
  opt.dt = dt;
  opt.v_max = v_max;
  opt.min_excitation = 0.3;
  const Vec3 F = Vec3(1, 1, 1).normalized();
  std::vector<std::array<int, 3>> offs;
  for (const Vec3 &d : sphere_directions(120))
    offs.push_back(receiver_offset(d, R / a));
  // A box in which every arrival faster than 1800 m/s is picked before the
  // first periodic image of the source reaches its receiver.
  const double t_need = 1.03 * R / 1800 + t0 + 1.3 / f0;
  int n = 2 * int(R / a);
  for (bool clear = false; !clear; n += clear ? 0 : 2) {
    clear = true;
    for (const auto &o : offs)
      clear = clear &&
              image_arrival(a * Vec3(o[0], o[1], o[2]), {n * a, n * a, n * a}, v_max) >= t_need;
  }
  opt.box = {n * a, n * a, n * a};
  const int samples = int(std::ceil((t_need + 0.5 / f0) / dt)) + 1;
  std::vector<std::array<SheetPrediction, 3>> pred;
  for (const auto &o : offs)
    pred.push_back(predict_arrivals(rays, lattice, a * Vec3(o[0], o[1], o[2]), F, opt));

  const auto u = lattice_traces<float>(med, a, n, dt, f0, t0, 1e10 * F, offs, samples);

  // The picker on Stokes at these distances and this sampling, for the
  // fastest qP and qS1 speeds accepted here: its near-field bias.
  std::vector<Vec3> xs;
  for (const auto &o : offs)
    xs.push_back(a * Vec3(o[0], o[1], o[2]));
  const auto stokes = stokes_pick_errors(4400, 2250, 2400, xs, f0, t0, dt, 0.3 / f0);
  double stokes_worst[2] = {0, 0};
  for (std::size_t r = 0; r < xs.size(); ++r) {
    stokes_worst[0] = std::max(stokes_worst[0], std::abs(stokes.p[r]));
    stokes_worst[1] = std::max(stokes_worst[1], std::abs(stokes.s[r]));
  }
  CHECK(stokes_worst[0] < 0.01); // 2.3 P wavelengths
  CHECK(stokes_worst[1] < 0.002);

  int accepted[3] = {0, 0, 0};
  double worst[3] = {0, 0, 0}, worst_exact[3] = {0, 0, 0}, worst_rest[3] = {0, 0, 0};
  for (std::size_t r = 0; r < offs.size(); ++r)
    for (int s = kQS1; s <= kQP; ++s) {
      const SheetPrediction &p = pred[r][s];
      std::vector<double> trace(samples, 0.0);
      for (int i = 0; i < 3; ++i)
        for (int q = 0; q < samples; ++q)
          trace[q] += p.projection[i] * u[3 * r + i][q];
      const ArrivalMeasurement m = measure_arrival(trace, p, opt, &exact);
      if (!m.excluded.empty())
        continue;
      ++accepted[s];
      const double err = m.t_measured / p.t_continuum - 1; // lattice vs R/|v_g|
      const double cont = m.t_exact / p.t_continuum - 1;   // exact continuum vs R/|v_g|
      const double disp = p.t_lattice / p.t_continuum - 1; // the lattice's dispersion
      INFO(sheet_name(s) << " receiver " << r << ": measured " << 100 * err << " %, exact "
                         << "continuum " << 100 * cont << " %, lattice dispersion " << 100 * disp
                         << " %");
      // The exact continuum arrival (no group velocity in it) is where
      // R/|v_g| puts it, up to the near field at 2-5 wavelengths (Stokes
      // above: < 1 %).
      CHECK(std::abs(cont) < 0.01);
      // The lattice arrives where the continuum does plus its dispersion
      // delay, to first order in that delay (here up to 5 %: 1 % left).
      CHECK(std::abs(err - cont - disp) < 0.01);
      // Small, as the resolution says: at 8 points per wavelength the
      // lattice's qP / qS1 phase errors reach ~2.5 / ~5 %.
      CHECK(std::abs(err) < (s == kQP ? 0.035 : 0.065));
      worst[s] = std::max(worst[s], std::abs(err));
      worst_exact[s] = std::max(worst_exact[s], std::abs(cont));
      worst_rest[s] = std::max(worst_rest[s], std::abs(err - cont - disp));
    }
  WARN("8 points per 2000 m/s wavelength; accepted qS1 "
       << accepted[kQS1] << ", qP " << accepted[kQP] << "; max |error| against R/|v_g| qS1 "
       << 100 * worst[kQS1] << " %, qP " << 100 * worst[kQP] << " % (exact continuum qS1 "
       << 100 * worst_exact[kQS1] << " %, qP " << 100 * worst_exact[kQP]
       << " %; measured - exact - lattice dispersion qS1 " << 100 * worst_rest[kQS1] << " %, qP "
       << 100 * worst_rest[kQP] << " %); picker on Stokes: P " << 100 * stokes_worst[0] << " %, S "
       << 100 * stokes_worst[1] << " %");
  CHECK(accepted[kQS1] >= 3);
  CHECK(accepted[kQP] >= 8);
}
