// The absorbing layers' reflection per incidence angle, wave type and
// medium, against a reflection-free reference: the same run on a box whose
// x+ side reaches so far that its own echo comes back after the window. The
// other faces are the same in both runs, so u - u_ref is the x+ layer's echo
// alone. A 2-D problem (a line source along the periodic y axis, x-z
// plane): receivers at the source's distance from the layer, at heights that
// put the specular reflection at 0 to 75 degrees; the echo is measured
// against the incident wave at the receiver's mirror image in the
// reference run (what a perfect mirror would send back). Shared by
// tests/test_pml.cpp and perf/pml_echo.cpp.
#pragma once

#include "pml_layer.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/scene/source.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

namespace dlm::test {

struct Reflection {
  std::vector<double> angle, R;
};

inline Reflection reflection(const Medium &med, Wave wave, double ppw, const Layer &lay,
                             const std::vector<double> &angles, int trace = -1) {
  const double a = 5.0;
  const StiffnessInversion inv(a);
  const Coefficients c = inv.solve(med);
  const double vmax = std::sqrt(med.C.diagonal().head<3>().maxCoeff() / med.rho);
  const double v = wave == Wave::P ? vmax : std::sqrt(med.C(3, 3) / med.rho);
  const double f0 = v / (ppw * a);
  // An anisotropic medium's waves are slower and faster than along the axes:
  // the window waits for the slowest echo of the wave (qP, or either qS),
  // and the reference box reaches beyond what the fastest qP covers (no
  // group speed exceeds the largest phase speed). Isotropic: vp and vs.
  double v_fast = 0, v_slow = 1e300;
  for (const Vec3 &n : sphere_directions(2000)) {
    const Vec3 c = christoffel_velocities(med, n);
    v_fast = std::max(v_fast, c[2]);
    v_slow = std::min(v_slow, wave == Wave::P ? c[2] : c[0]);
  }
  const int T = lay.thickness, D = 24; // source and receivers D sites from the layer
  const double tmax = std::tan(angles.back() * M_PI / 180);
  const int half = int(std::ceil(2 * D * tmax)) + 30;
  const int nz = 2 * ((half + 40) / 2) * 2, nx = 2 * ((D + T + 40) / 2 + 1);
  const double t0 = 1.2 / f0;
  // Window: the longest reflected path plus the wavelet.
  const double path = 2 * D * a / std::cos(angles.back() * M_PI / 180);
  const double dt = 0.5 * certify(med, inv, c).dt_max;
  const int steps = int((path / (0.95 * std::min(v, v_slow)) + t0 + 1.5 / f0) / dt);
  const double far = std::max(vmax, v_fast) * steps * dt; // keeps the reference's echo out
  const int ext = 2 * (int(far / a / 2) + T + 2);
  auto run = [&](bool reference, const std::vector<std::array<double, 3>> &rec) {
    const int nxr = reference ? nx + ext : nx;
    EngineOptions opt;
    opt.dt = dt;
    opt.grid.periodic = {false, true, false};
    opt.absorber.thickness = {T, T, 0, 0, T, T};
    if (lay.pml) {
      set_pml(opt, lay, vmax, T, a, f0);
    } else {
      const double s = lay.strength > 0 ? lay.strength : kDefaultAbsorbingStrength;
      opt.absorber.sponge_eta_max = absorbing_eta_max(s, T, vmax, a);
    }
    Engine<double, Kokkos::DefaultExecutionSpace> eng(uniform_site_medium(med, a, {nxr, 2, nz}),
                                                      opt);
    const std::array<int, 3> pts{nxr, 2, nz};
    const double xs = (nx - 1 - T - D) * a, zs = (nz / 2) * a;
    std::vector<SiteForce> f;
    for (int j = 0; j < 2; ++j) {
      const std::array<double, 3> x{xs, j * a, zs};
      if (wave == Wave::P) {
        for (const auto &sf : moment_forces(x, {1, 1, 1, 0, 0, 0}, a, pts))
          f.push_back(sf);
      } else {
        for (const auto &w : spread_weights(x, a, pts))
          f.push_back({w.site, wave == Wave::SH ? std::array<double, 3>{0, w.w, 0}
                                                : std::array<double, 3>{w.w, 0, 0}});
      }
    }
    eng.add_source(f);
    std::vector<std::vector<SiteWeight>> w;
    for (const auto &x : rec)
      w.push_back(spread_weights(x, a, pts));
    eng.set_receivers(w, steps);
    for (int n = 0; n < steps; ++n) {
      eng.record(n);
      eng.step({ricker(n * dt, f0, t0)});
    }
    return eng.recorded();
  };
  const double X = (nx - 1 - T) * a, xs = X - D * a, zs = (nz / 2) * a;
  std::vector<std::array<double, 3>> rec, mirror;
  for (double th : angles) {
    const double h = 2 * D * a * std::tan(th * M_PI / 180);
    rec.push_back({xs, 0.5 * a, zs + h});
    mirror.push_back({2 * X - xs, 0.5 * a, zs + h});
  }
  std::vector<std::array<double, 3>> both = rec;
  both.insert(both.end(), mirror.begin(), mirror.end());
  const auto u = run(false, rec), ur = run(true, both);
  Reflection out;
  const int nr = int(rec.size());
  for (int r = 0; r < nr; ++r) {
    double echo = 0, inc = 0;
    for (int n = 0; n < steps; ++n) {
      double e2 = 0, i2 = 0;
      for (int k = 0; k < 3; ++k) {
        e2 += std::pow(u(3 * r + k, n) - ur(3 * r + k, n), 2);
        i2 += std::pow(ur(3 * (nr + r) + k, n), 2);
      }
      echo = std::max(echo, std::sqrt(e2));
      inc = std::max(inc, std::sqrt(i2));
    }
    // trace = r prints receiver r's echo and incident amplitude every 10
    // steps: a reflection passes, a growing layer climbs to the end.
    if (trace == r)
      for (int n = 0; n < steps; n += 10) {
        double e2 = 0, i2 = 0;
        for (int k = 0; k < 3; ++k) {
          e2 += std::pow(u(3 * r + k, n) - ur(3 * r + k, n), 2);
          i2 += std::pow(ur(3 * (nr + r) + k, n), 2);
        }
        std::printf("trace step %5d echo %.4e incident %.4e\n", n, std::sqrt(e2), std::sqrt(i2));
      }
    out.angle.push_back(angles[r]);
    out.R.push_back(echo / inc);
  }
  return out;
}

} // namespace dlm::test
