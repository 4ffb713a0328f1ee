// The planner's boundary echoes (plan/echo.hpp) against independent
// references: energy conservation at an undamped rigid wall, a time-domain
// run of the same damped chain, and image sources written out by hand.
#include "dlm/plan/echo.hpp"
#include "dlm/scene/absorbing.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace dlm;

TEST_CASE("an undamped layer in front of a rigid wall reflects everything", "[plan][echo]") {
  const double v = 1730, a = 4;
  for (double ppw : {5.0, 10.0, 40.0})
    for (double deg : {0.0, 30.0, 60.0}) {
      const double omega = 2 * M_PI * v / (ppw * a);
      CHECK(sponge_reflection(omega, deg * M_PI / 180, v, a, 30, 0.0) ==
            Approx(1.0).epsilon(1e-12));
    }
}

namespace {

// The same chain (sites j < 0 free, 0..T damped by eta_max (j / T)^2, rigid
// at T + 1) stepped in time: a narrow-band pulse of angular frequency omega
// comes in from the left; the reflected pulse's peak over the incident's.
double chain_reflection_in_time(double omega, double v, double a, int T, double eta_max) {
  const int left = 3000, n = left + T + 2; // site i: chain index j = i - left
  const double s = v * v / (a * a), dt = 0.05 / std::sqrt(s);
  const double k = 2 * std::asin(omega / (2 * std::sqrt(s))) / a; // the chain's wavenumber
  const double vg = a * std::sqrt(s) * std::cos(k * a / 2);       // its group velocity
  const double width = 200 * a, x0 = (left - 2000) * a;
  std::vector<double> u(n, 0.0), up(n, 0.0), un(n, 0.0), eta(n, 0.0);
  for (int i = left; i <= left + T; ++i)
    eta[i] = eta_max * std::pow(double(i - left) / T, 2);
  auto pulse = [&](double x, double t) { // right-going packet
    const double xi = x - x0 - vg * t;
    return std::exp(-xi * xi / (2 * width * width)) * std::cos(k * (x - x0) - omega * t);
  };
  for (int i = 0; i < left; ++i) {
    u[i] = pulse(i * a, 0);
    up[i] = pulse(i * a, -dt);
  }
  const int probe = left - 1300;
  const long steps = long((2.0 * 2000 + 600) * a / vg / dt);
  double incident = 0, reflected = 0;
  const long t_split = long(((left - x0 / a) * a) / vg / dt); // the packet meets the layer
  for (long t = 0; t < steps; ++t) {
    for (int i = 1; i < n - 1; ++i) {
      const double g = 0.5 * eta[i] * dt, f = s * (u[i + 1] - 2 * u[i] + u[i - 1]);
      un[i] = (2 * u[i] - (1 - g) * up[i] + dt * dt * f) / (1 + g);
    }
    un[n - 1] = 0; // the rigid wall
    un[0] = 0;
    std::swap(up, u);
    std::swap(u, un);
    (t < t_split ? incident : reflected) =
        std::max(t < t_split ? incident : reflected, std::abs(u[probe]));
  }
  return reflected / incident;
}

} // namespace

TEST_CASE("the sponge's reflection matches the same chain run in time", "[plan][echo]") {
  const double v = 3000, a = 5;
  const int T = 30;
  const double eta = absorbing_eta_max(kDefaultAbsorbingStrength, T, v, a);
  for (double ppw : {10.0, 20.0, 40.0}) {
    const double omega = 2 * M_PI * v / (ppw * a);
    const double R = sponge_reflection(omega, 0.0, v, a, T, eta);
    const double Rt = chain_reflection_in_time(omega, v, a, T, eta);
    INFO("ppw " << ppw << ": frequency-domain R " << R << ", time-domain " << Rt);
    CHECK(R == Approx(Rt).epsilon(0.05));
  }
  // Waves much longer than the layer see the rigid wall behind it.
  CHECK(sponge_reflection(2 * M_PI * v / (2000 * a), 0.0, v, a, T, eta) > 0.9);
}

namespace {

Scene box_scene() {
  Scene s;
  s.grid.spacing = 5;
  s.grid.points = {200, 200, 200}; // 995 m
  s.grid.periodic = {true, true, false};
  s.time.duration = 2.0;
  RegionSpec r;
  r.medium = isotropic(3000, 1700, 2000);
  s.regions.push_back(r);
  SourceSpec src;
  src.position = {500, 500, 100};
  src.direction = {0, 0, 1};
  src.f0 = 20;
  s.sources.push_back(src);
  s.absorbing.thickness = 0; // rigid z faces
  return s;
}

} // namespace

TEST_CASE("a rigid face's echo is the image source's far field", "[plan][echo]") {
  const Scene s = box_scene();
  const auto faces = scene_face_layers(s, 3000);
  CHECK(faces[0].kind == FaceReflector::Open);
  CHECK(faces[4].kind == FaceReflector::Rigid);
  CHECK(faces[5].kind == FaceReflector::Rigid);
  const SourceBand band = source_band(s.sources[0]);
  const Vec3 xs(500, 500, 100), xr(700, 500, 100);
  const EchoPrediction e =
      predict_echo(s, faces, s.regions[0].medium, s.sources[0], band, xs, xr, 5);
  // By hand: a z force radiates P with (d.z)^2 / vp^4 and S with
  // (1 - (d.z)^2) / vs^4. The receiver sees S alone directly (d = x); its
  // images across z = 0 and z = 995 m lie at z = -100 and 1890 m.
  const double vp = 3000, vs = 1700, r = 200;
  auto far = [&](double dz) {
    const double L = std::hypot(r, dz), c2 = dz * dz / (L * L);
    return (c2 / std::pow(vp, 4) + (1 - c2) / std::pow(vs, 4)) / (L * L);
  };
  const double direct = 1 / std::pow(vs, 4) / (r * r);
  // Then the two faces in turn (z- then z+, or z+ then z-): images at z = 2090
  // and -1890 m.
  const double expected = std::sqrt((far(200) + far(1890 - 100) + 2 * far(1990)) / direct);
  CHECK(e.misfit == Approx(expected).epsilon(1e-9));
  CHECK(e.face == 4); // the near face
  CHECK(e.sheet < 2); // an S wave
  CHECK(e.angle_deg == Approx(45).epsilon(1e-9));

  // Recorded only until time.duration: a record that ends before the near
  // face's S echo (0.06 + 283 m / 1700 m/s = 0.226 s, the P echo 0.154 s) but
  // after the direct S wave (0.178 s) keeps the P echo alone.
  Scene early = s;
  early.time.duration = 0.2;
  early.sources[0].t0 = 0.06;
  const EchoPrediction p =
      predict_echo(early, faces, s.regions[0].medium, early.sources[0], band, xs, xr, 5);
  const double L = std::hypot(r, 200.0), c2 = 0.5;
  CHECK(p.misfit < 0.5 * e.misfit);
  CHECK(p.misfit > 0.9 * std::sqrt(c2 / std::pow(vp, 4) / (L * L) / direct));
  CHECK(p.sheet == 2);
}
