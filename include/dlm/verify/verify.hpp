// Verification runs shared by tests/ and perf/: a point force in a
// homogeneous isotropic medium against the Stokes solution, and a spread
// force in any homogeneous medium on a periodic box against the continuum
// mode sum.
#pragma once

#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/verify/continuum.hpp"
#include "dlm/verify/reference.hpp"

#include <chrono>
#include <cmath>
#include <vector>

namespace dlm {

// The site offset nearest to `cells` spacings along d (i + j + k even).
inline std::array<int, 3> site_offset_along(const std::array<double, 3> &d, double cells) {
  const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  std::array<int, 3> o;
  for (int q = 0; q < 3; ++q)
    o[q] = int(std::lround(cells * d[q] / norm));
  if ((o[0] + o[1] + o[2]) % 2)
    o[0] += 1;
  return o;
}

// Steps the engine `steps` times under its one source's Ricker wavelet,
// recording the receivers before every step and after the last (steps + 1
// samples).
template <class Engine>
void record_ricker(Engine &eng, long steps, double dt, double f0, double t0) {
  for (long s = 0; s <= steps; ++s) {
    eng.record(int(s));
    if (s < steps)
      eng.step({ricker(s * dt, f0, t0)});
  }
}

// Displacement [3 * receiver + component][sample] for a force F ricker(t) at
// site (0, 0, 0) of a periodic n^3 box of a homogeneous medium, receivers at
// the given offsets (wrapped into the box), samples samples.
template <class Scalar>
std::vector<std::vector<double>>
lattice_traces(const Medium &m, double a, int n, double dt, double f0, double t0, const Vec3 &F,
               const std::vector<std::array<int, 3>> &offs, int samples) {
  EngineOptions opt;
  opt.dt = dt;
  opt.grid.periodic = {true, true, true};
  Engine<Scalar, Kokkos::DefaultExecutionSpace> eng(uniform_site_medium(m, a, {n, n, n}), opt);
  eng.add_source({SiteForce{{0, 0, 0}, {F[0], F[1], F[2]}}});
  std::vector<std::vector<SiteWeight>> rw;
  for (const auto &o : offs)
    rw.push_back({SiteWeight{{(o[0] % n + n) % n, (o[1] % n + n) % n, (o[2] % n + n) % n}, 1.0}});
  eng.set_receivers(rw, samples);
  record_ricker(eng, samples - 1, dt, f0, t0);
  Kokkos::fence();
  const auto rec = eng.recorded();
  std::vector<std::vector<double>> out(rec.extent(0), std::vector<double>(samples));
  for (std::size_t r = 0; r < rec.extent(0); ++r)
    for (int s = 0; s < samples; ++s)
      out[r][s] = double(rec(r, s));
  return out;
}

struct StokesCase {
  double vp = 3000, vs = 1700, rho = 2400;
  double ppw = 10;                 // spacings per S wavelength at the Ricker's f0
  double spacing = 10;             // a, m
  double offset_wavelengths = 1.5; // receiver distance in S wavelengths
  double dt_fraction = 0.5;
  int absorbing = 20;
  // The layers: the sponge at `strength`, or the scene's PML
  // (boundary.absorber = "pml": AbsorberOptions::use_pml, R = kDefaultPmlReflection).
  bool pml = false;
  double strength = kDefaultAbsorbingStrength;
  // The domain: margin < 0, so large that no echo reaches a receiver within
  // the window (the misfit is the lattice's alone); margin >= 0, as a user
  // sizes it: the receivers' box plus `margin` sites, then the layers (their
  // echoes count).
  int margin = -1;
};

struct StokesResult {
  double f0 = 0, dt = 0;
  int points = 0;
  long steps = 0;
  double wall_s = 0; // time stepping only
  double per_step_s = 0;
  double misfit = 0; // relative L2 over all receivers and significant components
  std::vector<double> receiver_misfit;
  std::vector<double> receiver_energy;             // sum of the reference's squares, per receiver
  std::vector<std::array<int, 3>> receiver_offset; // sites from the source
};

// Receivers sit on sites at about offset_wavelengths along [100], [110],
// [111] and [201]; the force is vertical (z) at a site.
template <class Scalar, class Space> StokesResult stokes_misfit(const StokesCase &c) {
  const double a = c.spacing, f0 = c.vs / (c.ppw * a), t0 = 1.2 / f0;
  const double R = c.offset_wavelengths * c.ppw * a;
  const double t_end = R / c.vs + t0 + 1.5 / f0;
  // Half-width: far enough that nothing reflected from the boundary reaches a
  // receiver before t_end (source -> layer -> receiver at vp), so the misfit
  // measures the lattice and not the absorbing layer.
  int half = c.margin >= 0 ? int(std::ceil(R / a)) + c.margin + c.absorbing
                           : int(std::ceil(0.5 * (c.vp * t_end + R) / a)) + c.absorbing + 2;
  half += half % 2; // the source (half, half, half) must be a site: 3 half even
  const int n = 2 * half + 2;
  const Medium med = isotropic(c.vp, c.vs, c.rho);
  const StiffnessInversion inv(a);
  const auto cert = certify(med, inv, inv.solve(med));
  StokesResult res;
  res.f0 = f0;
  res.points = n;
  res.dt = c.dt_fraction * cert.dt_max;
  EngineOptions opt;
  opt.dt = res.dt;
  opt.absorber.thickness = {c.absorbing, c.absorbing, c.absorbing,
                            c.absorbing, c.absorbing, c.absorbing};
  if (c.pml)
    opt.absorber.use_pml(c.absorbing, kDefaultPmlReflection, c.vp, a, f0);
  else
    opt.absorber.sponge_eta_max = absorbing_eta_max(c.strength, c.absorbing, c.vp, a);
  Engine<Scalar, Space> eng(uniform_site_medium(med, a, {n, n, n}), opt);
  const std::array<int, 3> s0{half, half, half};
  const double F = 1e10;
  eng.add_source({SiteForce{s0, {0.0, 0.0, F}}});
  // Receivers on sites (even offset parity) nearest to R along each direction.
  std::vector<std::array<int, 3>> offs;
  for (const auto &d :
       std::vector<std::array<double, 3>>{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {2, 0, 1}})
    offs.push_back(site_offset_along(d, R / a));
  std::vector<std::vector<SiteWeight>> rw;
  for (const auto &o : offs)
    rw.push_back({SiteWeight{{s0[0] + o[0], s0[1] + o[1], s0[2] + o[2]}, 1.0}});
  res.steps = long(std::ceil(t_end / res.dt));
  eng.set_receivers(rw, int(res.steps) + 1);
  const auto start = std::chrono::steady_clock::now();
  record_ricker(eng, res.steps, res.dt, f0, t0);
  Space().fence();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  res.per_step_s = res.wall_s / res.steps;
  const auto rec = eng.recorded();
  auto force = [&](double t) { return F * ricker(t, f0, t0); };
  double num = 0, den = 0;
  for (std::size_t r = 0; r < offs.size(); ++r) {
    const std::array<double, 3> x{offs[r][0] * a, offs[r][1] * a, offs[r][2] * a};
    std::vector<std::array<double, 3>> ref(res.steps + 1);
    double comp_energy[3] = {0, 0, 0};
    for (long s = 0; s <= res.steps; ++s) {
      ref[s] = stokes_point_force(x, {0, 0, 1}, c.vp, c.vs, c.rho, force, s * res.dt);
      for (int q = 0; q < 3; ++q)
        comp_energy[q] += ref[s][q] * ref[s][q];
    }
    const double emax = std::max({comp_energy[0], comp_energy[1], comp_energy[2]});
    double rn = 0, rd = 0;
    for (int q = 0; q < 3; ++q) {
      if (comp_energy[q] < 1e-6 * emax)
        continue; // a component that vanishes by symmetry
      for (long s = 0; s <= res.steps; ++s) {
        const double d = rec(3 * r + q, s) - ref[s][q];
        rn += d * d;
        rd += ref[s][q] * ref[s][q];
      }
    }
    res.receiver_misfit.push_back(std::sqrt(rn / rd));
    res.receiver_energy.push_back(rd);
    res.receiver_offset.push_back(offs[r]);
    num += rn;
    den += rd;
  }
  res.misfit = std::sqrt(num / den);
  return res;
}

// Slowest qS phase velocity over the sphere: it sets points per wavelength.
inline double min_qs_velocity(const Medium &m) {
  double v = 1e300;
  for (const Vec3 &d : sphere_directions(4000))
    v = std::min(v, christoffel_velocities(m, d)[0]);
  return v;
}

// A Gaussian-spread force (width sigma) with a Ricker wavelet in a periodic
// box of side `box` filled with `medium`; receivers on sites about `offset`
// from the source along [100], [110], [111], [201], [-121], [01-1]. The
// lattice and the continuum solve the same periodic problem, so the misfit
// is the lattice's alone, images included. The geometry is fixed in metres:
// only the spacing changes between runs.
struct ContinuumCase {
  Medium medium;
  double f0 = 20;      // Hz
  double spacing = 10; // a, m; box / a must be a multiple of 4
  double box = 320;    // m per axis
  double sigma = 10;   // m
  double offset = 110; // m
  double dt_fraction = 0.5;
};

struct ContinuumResult {
  double dt = 0, ppw = 0; // points per slowest-qS wavelength at f0
  int points = 0;
  long steps = 0, modes = 0;
  double wall_s = 0, per_step_s = 0, reference_s = 0;
  double misfit = 0;
  std::vector<double> receiver_misfit;
  std::vector<double> receiver_energy;             // sum of the reference's squares, per receiver
  std::vector<std::array<int, 3>> receiver_offset; // sites from the source
  Vec3 force = Vec3::Zero();                       // unit force direction
};

template <class Scalar, class Space> ContinuumResult continuum_misfit(const ContinuumCase &c) {
  const double a = c.spacing, f0 = c.f0, t0 = 1.2 / f0;
  const int n = int(std::lround(c.box / a));
  if (n % 4 != 0 || std::abs(n * a - c.box) > 1e-9 * c.box)
    throw std::invalid_argument("continuum_misfit: box / spacing must be a multiple of 4");
  const double vs = min_qs_velocity(c.medium);
  const double t_end = c.offset / vs + t0 + 1.5 / f0;
  const StiffnessInversion inv(a);
  const auto cert = certify(c.medium, inv, inv.solve(c.medium));
  require_stable(cert);
  ContinuumResult res;
  res.ppw = vs / (f0 * a);
  res.points = n;
  res.dt = c.dt_fraction * cert.dt_max;
  res.steps = long(std::ceil(t_end / res.dt));
  EngineOptions opt;
  opt.dt = res.dt;
  opt.grid.periodic = {true, true, true};
  Engine<Scalar, Space> eng(uniform_site_medium(c.medium, a, {n, n, n}), opt);
  const std::array<int, 3> s0{n / 2, n / 2, n / 2};
  const Vec3 force = Vec3(0.3, -0.5, 0.8).normalized() * 1e10;
  res.force = force.normalized();
  std::vector<SiteForce> forces;
  for (const auto &w : gaussian_site_weights(s0, c.sigma, a, {n, n, n}))
    forces.push_back({w.site, {w.w * force[0], w.w * force[1], w.w * force[2]}});
  eng.add_source(forces);
  std::vector<std::vector<SiteWeight>> rw;
  std::vector<std::array<double, 3>> xr;
  for (const auto &d : std::vector<std::array<double, 3>>{
           {1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {2, 0, 1}, {-1, 2, 1}, {0, 1, -1}}) {
    const std::array<int, 3> o = site_offset_along(d, c.offset / a);
    res.receiver_offset.push_back(o);
    rw.push_back({SiteWeight{{s0[0] + o[0], s0[1] + o[1], s0[2] + o[2]}, 1.0}});
    xr.push_back({(s0[0] + o[0]) * a, (s0[1] + o[1]) * a, (s0[2] + o[2]) * a});
  }
  eng.set_receivers(rw, int(res.steps) + 1);
  auto start = std::chrono::steady_clock::now();
  record_ricker(eng, res.steps, res.dt, f0, t0);
  Space().fence();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  res.per_step_s = res.wall_s / res.steps;
  const auto rec = eng.recorded();

  PeriodicBox pb;
  pb.medium = c.medium;
  pb.length = {n * a, n * a, n * a};
  pb.source = {s0[0] * a, s0[1] * a, s0[2] * a};
  pb.force = force;
  pb.sigma = c.sigma;
  start = std::chrono::steady_clock::now();
  const Seismograms ref = periodic_box_response(
      pb, xr, [&](double t) { return ricker(t, f0, t0); }, res.dt, int(res.steps) + 1);
  res.reference_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  res.modes = ref.modes;
  double num = 0, den = 0;
  for (int r = 0; r < int(xr.size()); ++r) {
    double rn = 0, rd = 0;
    for (int q = 0; q < 3; ++q)
      for (int s = 0; s <= int(res.steps); ++s) {
        const double d = rec(3 * r + q, s) - ref.at(r, q, s);
        rn += d * d;
        rd += ref.at(r, q, s) * ref.at(r, q, s);
      }
    res.receiver_misfit.push_back(std::sqrt(rn / rd));
    res.receiver_energy.push_back(rd);
    num += rn;
    den += rd;
  }
  res.misfit = std::sqrt(num / den);
  return res;
}

} // namespace dlm
