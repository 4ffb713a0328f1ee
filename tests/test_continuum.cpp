// The continuum references, each against an independent closed form: the
// forced oscillator, the smoothed Ricker, the split-wavelet Stokes solution,
// and the periodic-box mode sum against Stokes before any image arrives.
#include "dlm/scene/source.hpp"
#include "dlm/verify/continuum.hpp"
#include "dlm/verify/reference.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace dlm;

TEST_CASE("the forced oscillator is integrated exactly", "[continuum]") {
  // u'' + w^2 u = sin(W t) from rest: u = (sin W t - (W / w) sin w t) / (w^2 - W^2);
  // for w = 0: u = t / W - sin(W t) / W^2.
  const double W = 37.0, dt = 1e-3;
  const int n = 800;
  auto g = [&](double t) { return std::sin(W * t); };
  for (double w : {0.0, 5.0, 120.0, 2500.0}) {
    const auto h = oscillator_response(w, g, dt, n);
    double err = 0, ref = 0;
    for (int s = 0; s < n; ++s) {
      const double t = s * dt;
      const double u = w == 0 ? t / W - std::sin(W * t) / (W * W)
                              : (std::sin(W * t) - W / w * std::sin(w * t)) / (w * w - W * W);
      err = std::max(err, std::abs(h[s] - u));
      ref = std::max(ref, std::abs(u));
    }
    INFO("omega " << w);
    CHECK(err < 1e-11 * ref);
  }
}

TEST_CASE("the smoothed Ricker is the Ricker convolved with a Gaussian", "[continuum]") {
  const double f0 = 20, t0 = 0.06;
  const auto plain = smoothed_ricker(f0, t0, 0.0);
  for (double t : {0.0, 0.03, 0.055, 0.06, 0.071, 0.1})
    CHECK(plain.f(t) == Approx(ricker(t, f0, t0)).margin(1e-14));
  const double st = 0.008;
  const auto sm = smoothed_ricker(f0, t0, st);
  for (double t : {0.03, 0.05, 0.06, 0.075, 0.09}) {
    // Simpson quadrature of int ricker(t - x) N(x; st) dx over +-10 st.
    const int q = 4000;
    const double h = 20 * st / q;
    double sum = 0;
    for (int i = 0; i <= q; ++i) {
      const double x = -10 * st + i * h;
      const double w = (i == 0 || i == q) ? 1 : (i % 2 ? 4 : 2);
      sum += w * ricker(t - x, f0, t0) * std::exp(-x * x / (2 * st * st));
    }
    sum *= h / 3 / (std::sqrt(2 * M_PI) * st);
    CHECK(sm.f(t) == Approx(sum).margin(1e-12));
    // once and twice are its integrals: their derivatives by central differences.
    const double e = 1e-6;
    CHECK((sm.once(t + e) - sm.once(t - e)) / (2 * e) == Approx(sm.f(t)).margin(1e-7));
    CHECK((sm.twice(t + e) - sm.twice(t - e)) / (2 * e) == Approx(sm.once(t)).margin(1e-9));
  }
  CHECK(std::abs(sm.once(1.0)) < 1e-30); // both integrals vanish after the pulse
  CHECK(std::abs(sm.twice(1.0)) < 1e-30);
}

TEST_CASE("the split-wavelet Stokes solution reduces to A&R 4.23", "[continuum]") {
  const double vp = 3000, vs = 1700, rho = 2400, f0 = 20, t0 = 0.06;
  const auto w = smoothed_ricker(f0, t0, 0.0);
  auto F = [&](double t) { return ricker(t, f0, t0); };
  for (const auto &x : {std::array<double, 3>{40, 10, -25}, std::array<double, 3>{0, 90, 60}})
    for (double t : {0.05, 0.07, 0.09, 0.12}) {
      const auto a = stokes_point_force(x, {0.3, -0.5, 0.8}, vp, vs, rho, F, t, 20000);
      const auto b = stokes_point_force(x, {0.3, -0.5, 0.8}, vp, vs, rho, w, w, t);
      const double scale = std::abs(a[0]) + std::abs(a[1]) + std::abs(a[2]);
      for (int c = 0; c < 3; ++c)
        CHECK(b[c] == Approx(a[c]).margin(1e-7 * scale));
    }
}

TEST_CASE("the periodic-box mode sum equals Stokes until the first image arrives", "[continuum]") {
  // Isotropic box with a Gaussian force density (sigma 20 m): beyond a few
  // sigma the whole-space field is Stokes with the P pulse smoothed by
  // sigma/vp and the S pulse by sigma/vs. Periodic images are >= L - r away,
  // so nothing else reaches the receivers before (L - r) / vp.
  const double vp = 3000, vs = 1700, rho = 2400, f0 = 20, t0 = 0.06, sigma = 20, L = 760;
  PeriodicBox box;
  box.medium = isotropic(vp, vs, rho);
  box.length = {L, L, L};
  box.source = {L / 2, L / 2, L / 2};
  box.force = Vec3(0.2, -0.4, 0.9).normalized() * 1e10;
  box.sigma = sigma;
  const std::vector<std::array<double, 3>> offsets{{120, 0, 0}, {70, 70, 69}, {-40, 90, -60}};
  std::vector<std::array<double, 3>> rec;
  for (const auto &o : offsets)
    rec.push_back({box.source[0] + o[0], box.source[1] + o[1], box.source[2] + o[2]});
  const double dt = 1e-3;
  const int n = 200; // 0.2 s < (760 - 121) / 3000 = 0.213 s
  auto g = [&](double t) { return ricker(t, f0, t0); };
  const Seismograms u = periodic_box_response(box, rec, g, dt, n);
  const auto P = smoothed_ricker(f0, t0, sigma / vp), S = smoothed_ricker(f0, t0, sigma / vs);
  const Vec3 fn = box.force.normalized();
  double num = 0, den = 0;
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < n; ++s) {
      const auto ref =
          stokes_point_force(offsets[r], {fn[0], fn[1], fn[2]}, vp, vs, rho, P, S, s * dt);
      for (int c = 0; c < 3; ++c) {
        const double d = u.at(r, c, s) - box.force.norm() * ref[c];
        num += d * d;
        den += std::pow(box.force.norm() * ref[c], 2);
      }
    }
  INFO("modes " << u.modes << ", relative L2 misfit " << std::sqrt(num / den));
  CHECK(u.modes > 50000);
  CHECK(std::sqrt(num / den) < 1e-4);
}
