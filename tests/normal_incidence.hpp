// The sponge's echo at normal incidence against a reflection-free
// reference (a longer bar): shared by tests/test_boundary.cpp and
// perf/absorbing_strength.cpp (the scan that chose kDefaultAbsorbingStrength).
#pragma once

#include "host_state.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/scene/source.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace dlm::test {

struct NormalReflection {
  double incident = 0;     // peak |ux| of the incident arrival at the receiver
  double reflected = 0;    // peak |ux| of the reflected arrival (reference subtracted)
  double R = 0;            // reflected / incident
  double R_window = 0;     // the same from time windows alone (no reference)
  double energy_ratio = 0; // energy of the echo outside the layers / E(0)
  double growth = 0;       // max over the run of E(t) / E(0) - 1
};

// Normal-incidence P pulse on a quasi-1-D bar (periodic 4 x 4 cross-section)
// with absorbing layers of `thickness` sites on both x faces. The pulse is a
// spatial Ricker of dominant wavelength ppw * a, launched one-way: u(t - dt)
// comes from the lattice's own Verlet dispersion along [100], so no spurious
// left-going wave is made. The lattice is dispersive, so the incident pulse
// trails a slow coda of short waves that time windows cannot tell from an
// echo (at 5 points per wavelength it dominates). The echo is therefore the
// difference from a reference run on a bar 120 sites longer, identical up to
// the layer, whose own echo comes back long after the measurement.
template <class Space>
NormalReflection normal_incidence(double strength, int thickness, double ppw) {
  const double a = 5.0, vp = 3000.0;
  const int nx = 240, nref = nx + 120, nyz = 4, T = thickness;
  const Medium med = isotropic(vp, 1700, 2400);
  const StiffnessInversion inv(a);
  const Coefficients c = inv.solve(med);
  static const double dt_max = certify(med, inv, c).dt_max; // the scan's slow part
  EngineOptions opt;
  opt.dt = 0.5 * dt_max;
  opt.grid.periodic = {false, true, true};
  opt.absorber.thickness = {T, T, 0, 0, 0, 0};
  opt.absorber.sponge_eta_max = absorbing_eta_max(strength, T, vp, a);
  Engine<double, Space> eng(uniform_site_medium(med, a, {nx, nyz, nyz}), opt);
  Engine<double, Space> ref(uniform_site_medium(med, a, {nref, nyz, nyz}), opt);
  const double dt = opt.dt, lambda = ppw * a, x0 = 70 * a, xr = 140.25 * a;

  // The pulse on the 1-D index grid, and its state one step earlier by DFT
  // (over the reference length, so that both bars start identical).
  std::vector<double> now(nref), before(nref, 0.0);
  for (int i = 0; i < nref; ++i) {
    const double q = M_PI * (i * a - x0) / lambda;
    now[i] = (1 - 2 * q * q) * std::exp(-q * q);
  }
  const Stencil st = build_stencil(inv.springs(), c);
  const double mass = med.rho * inv.springs().volume_per_particle();
  for (int n = 0; n <= nref / 2; ++n) {
    const double k = 2 * M_PI * n / (nref * a);
    // Along [100] D(k) is diagonal by cubic symmetry: (0,0) is the P branch.
    const double d = dynamical_matrix(st, a, Vec3(k, 0, 0))(0, 0).real();
    const double omega = 2 / dt * std::asin(0.5 * dt * std::sqrt(std::max(d, 0.0) / mass));
    std::complex<double> cn = 0;
    for (int i = 0; i < nref; ++i)
      cn += now[i] * std::polar(1.0, -k * i * a);
    const double w = (n == 0 || n == nref / 2) ? 1.0 : 2.0;
    for (int i = 0; i < nref; ++i) // right-going: u = Re c e^{i(kx - wt)} at t = -dt
      before[i] += w / nref * (cn * std::polar(1.0, k * i * a + omega * dt)).real();
  }
  HostState<double, Space> h(eng.state()), hr(ref.state());
  for_sites(eng.layout(), [&](int i, int, int, int s) {
    h.ux(s) = now[i];
    h.px(s) = before[i];
  });
  for_sites(ref.layout(), [&](int i, int, int, int s) {
    hr.ux(s) = now[i];
    hr.px(s) = before[i];
  });
  h.push(eng.state());
  hr.push(ref.state());

  const double x_inner = (nx - 1 - T) * a, x_wall = (nx - 1) * a;
  // Energy time: the echo off mid-layer is 2 wavelengths (plus the layer's
  // depth spread) clear of the x- layer, so all of it is outside the layers.
  const double x_mid = x_inner + 0.5 * T * a, p_e = 1.5 * T * a + 2 * lambda;
  const long n_energy = std::lround((2 * x_mid - x0 - p_e) / vp / dt);
  // Receiver: until the echo off the wall itself is 3 wavelengths past.
  const long n_end = std::max(n_energy, std::lround((2 * x_wall - xr - x0 + 3 * lambda) / vp / dt));
  const int samples = int(n_end + 1);
  eng.set_receivers({spread_weights({xr, 1.5 * a, 1.5 * a}, a, {nx, nyz, nyz})}, samples);
  ref.set_receivers({spread_weights({xr, 1.5 * a, 1.5 * a}, a, {nref, nyz, nyz})}, samples);

  NormalReflection r;
  const double e0 = eng.energy().total();
  for (long n = 0; n <= n_end; ++n) {
    if (n % 50 == 0)
      r.growth = std::max(r.growth, eng.energy().total() / e0 - 1);
    if (n == n_energy) {
      // The echo's energy: the difference from the reference outside the
      // layers, evaluated by the (linear, undamped) energy of the bar; then
      // the bar's own state goes back.
      h.pull(eng.state());
      hr.pull(ref.state());
      HostState<double, Space> z(eng.state());
      for_sites(eng.layout(), [&](int i, int j, int k, int s) {
        const int sr = ref.layout().index(i, j, FccLayout::m_of(k));
        const bool out = i >= T && i <= nx - 1 - T;
        z.ux(s) = out ? h.ux(s) - hr.ux(sr) : 0.0;
        z.uy(s) = out ? h.uy(s) - hr.uy(sr) : 0.0;
        z.uz(s) = out ? h.uz(s) - hr.uz(sr) : 0.0;
        z.px(s) = out ? h.px(s) - hr.px(sr) : 0.0;
        z.py(s) = out ? h.py(s) - hr.py(sr) : 0.0;
        z.pz(s) = out ? h.pz(s) - hr.pz(sr) : 0.0;
      });
      z.push(eng.state());
      r.energy_ratio = eng.energy().total() / e0;
      h.push(eng.state());
    }
    eng.record(int(n));
    ref.record(int(n));
    eng.step();
    ref.step();
  }
  const auto u = eng.recorded(), u_ref = ref.recorded();
  // Time windows: split halfway between the incident peak and the earliest
  // echo (off the layer's inner edge).
  const double t_split = 0.5 * ((xr - x0) + (2 * x_inner - xr - x0)) / vp;
  double inc_window = 0, ref_window = 0;
  for (int n = 0; n < samples; ++n) {
    r.incident = std::max(r.incident, std::abs(u_ref(0, n)));
    r.reflected = std::max(r.reflected, std::abs(u(0, n) - u_ref(0, n)));
    double &w = n * dt < t_split ? inc_window : ref_window;
    w = std::max(w, std::abs(u(0, n)));
  }
  r.R = r.reflected / r.incident;
  r.R_window = ref_window / inc_window;
  return r;
}

} // namespace dlm::test
