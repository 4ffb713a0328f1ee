#include "dlm/verify/group_velocity.hpp"

#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/verify/reference.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>

namespace dlm {
namespace {

int voigt(int i, int j) {
  static const int v[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
  return v[i][j];
}

// Orthonormal t1, t2 spanning the plane normal to the unit vector n.
std::pair<Vec3, Vec3> tangent_basis(const Vec3 &n) {
  const Vec3 helper = std::abs(n[0]) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 t1 = (helper - helper.dot(n) * n).normalized();
  return {t1, n.cross(t1)};
}

// Gnomonic chart about n0: the identity metric at xi = 0, so first and
// second derivatives there are those on the sphere.
Vec3 on_sphere(const Vec3 &n0, const Vec3 &t1, const Vec3 &t2, double x1, double x2) {
  return (n0 + x1 * t1 + x2 * t2).normalized();
}

std::string percent(double x) {
  std::ostringstream s;
  s.precision(3);
  s << 100.0 * x << " %";
  return s.str();
}

// Template half-length and taper: flat to 0.6/f0 (the Ricker is 2 % of its
// peak there), cos^2 to zero at 1/f0, so that truncating the slowly decaying
// Hilbert-turned pulse stays symmetric and little else enters the window.
constexpr double kTemplateFlat = 0.6, kTemplateEnd = 1.0;
double template_taper(double u_f0) {
  const double a = std::abs(u_f0);
  if (a <= kTemplateFlat)
    return 1.0;
  if (a >= kTemplateEnd)
    return 0.0;
  const double c = std::cos(0.5 * M_PI * (a - kTemplateFlat) / (kTemplateEnd - kTemplateFlat));
  return c * c;
}

// source.hpp's ricker (that file lives in the engine library, not here).
double ricker_wavelet(double t, double f0, double t0) {
  const double x = M_PI * f0 * (t - t0);
  return (1.0 - 2.0 * x * x) * std::exp(-x * x);
}

} // namespace

const char *sheet_name(int sheet) {
  static const char *names[3] = {"qS2", "qS1", "qP"};
  return sheet >= 0 && sheet < 3 ? names[sheet] : "?";
}

double stiffness_tensor(const Mat6 &c, int i, int j, int k, int l) {
  return c(voigt(i, j), voigt(k, l));
}

PlaneWave plane_wave(const Medium &m, const Vec3 &n_in, int sheet) {
  PlaneWave w;
  w.n = n_in.normalized();
  Eigen::SelfAdjointEigenSolver<Mat3> eig(christoffel(m.C, w.n) / m.rho);
  const Vec3 lam = eig.eigenvalues().cwiseMax(0.0);
  w.v = std::sqrt(lam[sheet]);
  w.e = eig.eigenvectors().col(sheet).normalized();
  // Near a degeneracy the polarisation, and with it v_g, turns abruptly.
  const double v0 = std::sqrt(lam[0]), v1 = std::sqrt(lam[1]), v2 = std::sqrt(lam[2]);
  const double lower = (v1 - v0) / v1, upper = (v2 - v1) / v2;
  w.gap = sheet == 0 ? lower : sheet == 2 ? upper : std::min(lower, upper);
  for (int i = 0; i < 3; ++i) {
    double s = 0.0;
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l)
          s += stiffness_tensor(m.C, i, j, k, l) * w.e[j] * w.e[l] * w.n[k];
    w.vg[i] = s / (m.rho * w.v);
  }
  return w;
}

double ray_slowness(const Medium &m, const Vec3 &n, const Vec3 &d, int sheet) {
  const Vec3 u = n.normalized();
  return u.dot(d) / christoffel_velocities(m, u)[sheet];
}

Eigen::Matrix2d ray_slowness_hessian(const Medium &m, const Vec3 &n, const Vec3 &d, int sheet) {
  // Second differences of h: steps of 1e-4 rad balance truncation (~1e-8)
  // against rounding (~1e-16 / 1e-8) at the 1e-8 level.
  const double eps = 1e-4;
  const auto [t1, t2] = tangent_basis(n);
  auto h = [&](double x1, double x2) {
    return ray_slowness(m, on_sphere(n, t1, t2, x1, x2), d, sheet);
  };
  const double h0 = h(0, 0);
  Eigen::Matrix2d H;
  H(0, 0) = (h(eps, 0) - 2 * h0 + h(-eps, 0)) / (eps * eps);
  H(1, 1) = (h(0, eps) - 2 * h0 + h(0, -eps)) / (eps * eps);
  H(0, 1) = H(1, 0) = (h(eps, eps) - h(eps, -eps) - h(-eps, eps) + h(-eps, -eps)) / (4 * eps * eps);
  return H;
}

RaySolver::RaySolver(const Medium &m, const RayOptions &opt) : m_(m), opt_(opt) {
  n_ = sphere_directions(opt.samples);
  for (auto &g : g_)
    g.resize(n_.size());
  vmin_ = INFINITY;
  vmax_ = 0.0;
  for (std::size_t i = 0; i < n_.size(); ++i)
    for (int s = 0; s < 3; ++s) {
      const PlaneWave w = plane_wave(m, n_[i], s);
      g_[s][i] = w.vg.normalized();
      vmin_ = std::min(vmin_, w.v);
      vmax_ = std::max(vmax_, w.v);
    }
}

RaySheet RaySolver::solve(const Vec3 &d_in, int sheet) const {
  RaySheet out;
  out.d = d_in.normalized();
  out.sheet = sheet;
  const Vec3 d = out.d;
  // The residual g - d (g the unit group direction): |r| = 2 sin(angle / 2),
  // zero only for g = +d.
  auto residual = [&](const Vec3 &n) -> Vec3 {
    return plane_wave(m_, n, sheet).vg.normalized() - d;
  };

  // Seeds: samples near d that are the best within seed_radius (one per
  // basin, so every branch of a triplication gets one), plus the very best.
  struct Cand {
    double angle;
    int i;
  };
  std::vector<Cand> cand;
  const double cos_seed = std::cos(opt_.seed_angle);
  for (std::size_t i = 0; i < n_.size(); ++i) {
    const double c = g_[sheet][i].dot(d);
    if (c > cos_seed)
      cand.push_back({std::acos(std::min(1.0, c)), int(i)});
  }
  std::sort(cand.begin(), cand.end(),
            [](const Cand &a, const Cand &b) { return a.angle < b.angle; });
  const double cos_radius = std::cos(opt_.seed_radius);
  std::vector<Vec3> seeds;
  for (std::size_t a = 0; a < cand.size(); ++a) {
    bool best = a < 16;
    if (!best) {
      best = true;
      for (std::size_t b = 0; b < a && best; ++b)
        if (n_[cand[b].i].dot(n_[cand[a].i]) > cos_radius)
          best = false;
    }
    if (best)
      seeds.push_back(n_[cand[a].i]);
  }

  // Levenberg-Marquardt on |g(n) - d|^2 in the tangent plane: it converges
  // to a solution, or stops at a local minimum of the angle (the closest the
  // sheet comes to d: a caustic or a singular point nearby).
  std::vector<Vec3> found;
  for (const Vec3 &seed : seeds) {
    Vec3 n = seed;
    Vec3 r = residual(n);
    double mu = 1e-3;
    bool converged = false;
    for (int it = 0; it < 100 && mu < 1e8; ++it) {
      if (r.norm() < 1e-12) {
        converged = true;
        break;
      }
      const auto [t1, t2] = tangent_basis(n);
      const double h = 1e-7;
      Eigen::Matrix<double, 3, 2> J;
      J.col(0) =
          (residual(on_sphere(n, t1, t2, h, 0)) - residual(on_sphere(n, t1, t2, -h, 0))) / (2 * h);
      J.col(1) =
          (residual(on_sphere(n, t1, t2, 0, h)) - residual(on_sphere(n, t1, t2, 0, -h))) / (2 * h);
      const Eigen::Matrix2d JtJ = J.transpose() * J;
      const Eigen::Vector2d Jtr = J.transpose() * r;
      Eigen::Vector2d step =
          (JtJ + mu * JtJ.trace() * Eigen::Matrix2d::Identity()).ldlt().solve(-Jtr);
      if (!step.allFinite())
        break;
      if (step.norm() > 0.05) // stay inside the basin: the map folds near cusps
        step *= 0.05 / step.norm();
      const Vec3 trial = on_sphere(n, t1, t2, step[0], step[1]);
      const Vec3 rt = residual(trial);
      if (rt.norm() < r.norm()) {
        n = trial;
        r = rt;
        mu = std::max(1e-12, mu / 3);
      } else {
        mu *= 4;
      }
    }
    if (!converged) {
      const double angle = 2 * std::asin(std::min(1.0, 0.5 * r.norm()));
      bool dup = false;
      for (const NearMiss &m : out.misses)
        dup = dup || (m.wave.n - n).norm() < 1e-3;
      if (!dup && angle < opt_.seed_angle) {
        NearMiss m;
        m.wave = plane_wave(m_, n, sheet);
        m.angle = angle;
        m.slowness = m.wave.n.dot(d) / m.wave.v;
        out.misses.push_back(m);
      }
      continue;
    }
    bool dup = false;
    for (const Vec3 &f : found)
      dup = dup || (f - n).norm() < 1e-6;
    if (!dup)
      found.push_back(n);
  }
  // A miss next to a found solution is that solution's basin, not a caustic.
  out.misses.erase(std::remove_if(out.misses.begin(), out.misses.end(),
                                  [&](const NearMiss &m) {
                                    for (const Vec3 &f : found)
                                      if ((f - m.wave.n).norm() < 1e-3)
                                        return true;
                                    return false;
                                  }),
                   out.misses.end());

  for (const Vec3 &n : found) {
    RayArrival a;
    a.wave = plane_wave(m_, n, sheet);
    a.slowness = a.wave.n.dot(d) / a.wave.v;
    const Eigen::Matrix2d H = ray_slowness_hessian(m_, a.wave.n, d, sheet);
    a.hessian_det = H.determinant();
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(H).eigenvalues();
    a.quarter_turns = (ev[0] > 0) + (ev[1] > 0);
    a.amplitude =
        1.0 / (4 * M_PI * m_.rho * std::pow(a.wave.v, 3) * std::sqrt(std::abs(a.hessian_det)));
    out.min_gap = std::min(out.min_gap, a.wave.gap);
    out.arrivals.push_back(a);
  }
  std::sort(out.arrivals.begin(), out.arrivals.end(),
            [](const RayArrival &a, const RayArrival &b) { return a.slowness < b.slowness; });
  out.near_singular = out.min_gap < opt_.singular_gap;
  return out;
}

// --- lattice dispersion ------------------------------------------------------

LatticeDispersion::LatticeDispersion(const Medium &m, double spacing, double dt)
    : m_(m), a_(spacing), dt_(dt) {
  const StiffnessInversion inv(spacing);
  stencil_ = build_stencil(inv.springs(), inv.solve(m));
  mass_ = m.rho * inv.springs().volume_per_particle();
}

double LatticeDispersion::phase_velocity(const Vec3 &n_in, int sheet, double omega) const {
  const Vec3 n = n_in.normalized();
  // Verlet: (u+ - 2u + u-)/dt^2 = -w_lat^2 u gives w_lat = 2/dt sin(omega dt/2).
  const double x = 0.5 * omega * dt_;
  if (x >= 0.5 * M_PI)
    return 0.0;
  const double target = 2.0 / dt_ * std::sin(x);
  auto f = [&](double kappa) {
    const double lam = dynamical_eigenvalues(stencil_, a_, kappa * n)[sheet];
    return std::sqrt(std::max(0.0, lam / mass_)) - target;
  };
  // Secant from the continuum wavenumber; the lattice is within a few % of it
  // where the pulse has energy. Beyond the zone's nearest face (L, at
  // sqrt(3)/2 pi/a) a root would be an alias: no lattice wave there.
  const double kmax = 0.5 * std::sqrt(3.0) * M_PI / a_;
  double k0 = target / christoffel_velocities(m_, n)[sheet], k1 = 1.01 * k0;
  double f0 = f(k0), f1 = f(k1);
  for (int it = 0; it < 40; ++it) {
    if (std::abs(k1 - k0) < 1e-14 * k1)
      return omega / k1;
    if (f1 == f0)
      break;
    const double k2 = k1 - f1 * (k1 - k0) / (f1 - f0);
    if (!(k2 > 0) || k2 > kmax)
      break;
    k0 = k1;
    f0 = f1;
    k1 = k2;
    f1 = f(k1);
  }
  return std::abs(f1) < 1e-10 * target ? omega / k1 : 0.0;
}

// --- pulses and the picker -----------------------------------------------------

double ricker_spectrum(double omega, double f0) {
  const double b = M_PI * f0;
  return std::sqrt(M_PI) * omega * omega / (2 * b * b * b) * std::exp(-omega * omega / (4 * b * b));
}

double turned_ricker(double t, double f0, double t0, int quarter_turns) {
  const int q = ((quarter_turns % 4) + 4) % 4;
  if (q == 0)
    return ricker_wavelet(t, f0, t0);
  if (q == 2)
    return -ricker_wavelet(t, f0, t0);
  // f_q(tau) = 1/pi int_0^inf F(w) cos(w tau - q pi/2) dw; Simpson to 10 pi f0,
  // where F has fallen to 1e-9 of its peak.
  const int n = 2000;
  const double wmax = 10 * M_PI * f0, h = wmax / n, tau = t - t0;
  double s = 0.0;
  for (int k = 1; k < n; ++k) {
    const double w = k * h;
    s += (k % 2 ? 4.0 : 2.0) * ricker_spectrum(w, f0) * std::sin(w * tau);
  }
  s += ricker_spectrum(wmax, f0) * std::sin(wmax * tau);
  return (q == 1 ? 1.0 : -1.0) * s * h / 3.0 / M_PI;
}

Pick pick_arrival(const std::vector<double> &trace, double dt, double f0, double t0,
                  int quarter_turns, double lag_guess, double half_window) {
  Pick p;
  // Template W(m dt) = f_q(m dt) about t0, tapered symmetrically.
  const int mlo = int(std::floor((t0 - kTemplateEnd / f0) / dt));
  const int mhi = int(std::ceil((t0 + kTemplateEnd / f0) / dt));
  std::vector<double> W(mhi - mlo + 1);
  for (int m = mlo; m <= mhi; ++m)
    W[m - mlo] = turned_ricker(m * dt, f0, t0, quarter_turns) * template_taper((m * dt - t0) * f0);
  const int klo = int(std::floor((lag_guess - half_window) / dt));
  const int khi = int(std::ceil((lag_guess + half_window) / dt));
  if (klo + mlo < 0 || khi + mhi >= int(trace.size()) || khi - klo < 2)
    return p;
  std::vector<double> c(khi - klo + 1, 0.0);
  for (int k = klo; k <= khi; ++k) {
    double s = 0.0;
    for (int m = mlo; m <= mhi; ++m)
      s += W[m - mlo] * trace[m + k];
    c[k - klo] = s;
  }
  const int best = int(std::max_element(c.begin(), c.end()) - c.begin());
  if (best == 0 || best == int(c.size()) - 1)
    return p;
  const double cm = c[best - 1], c0 = c[best], cp = c[best + 1];
  const double curv = cm - 2 * c0 + cp;
  if (!(curv < 0))
    return p;
  const double delta = 0.5 * (cm - cp) / curv;
  p.ok = true;
  p.lag = (klo + best + delta) * dt;
  p.peak = c0 - 0.25 * (cm - cp) * delta;
  return p;
}

TraceModel trace_model(double f0, double t0, int frequencies) {
  TraceModel m;
  m.f0 = f0;
  m.t0 = t0;
  // To 8 pi f0 (the spectrum is 5e-6 of its peak there); the grid repeats
  // the trace every 2 pi / dw = 0.25 frequencies / f0 seconds.
  const double wmax = 8 * M_PI * f0;
  for (int k = 1; k <= frequencies; ++k)
    m.omega.push_back(k * wmax / frequencies);
  return m;
}

std::vector<double> synthesise(const TraceModel &model, double dt, int samples, int first,
                               int last) {
  std::vector<double> u(samples, 0.0);
  first = std::max(0, first);
  last = std::min(samples, last);
  if (first >= last)
    return u;
  const std::size_t nw = model.omega.size();
  const double dw = model.omega.empty() ? 0.0 : model.omega[0];
  for (const ModelArrival &a : model.arrivals) {
    const double turn = 0.5 * M_PI * a.quarter_turns;
    for (std::size_t k = 0; k < nw; ++k) {
      if (!std::isfinite(a.delay[k])) // a frequency this wave does not carry
        continue;
      const double w = model.omega[k];
      const double amp = a.weight * ricker_spectrum(w, model.f0) * dw / M_PI;
      // exp(i w (t - t0 - delay) - i turn), advanced by exp(i w dt) per sample.
      std::complex<double> z = std::polar(amp, w * (first * dt - model.t0 - a.delay[k]) - turn);
      const std::complex<double> rot = std::polar(1.0, w * dt);
      for (int s = first; s < last; ++s) {
        u[s] += z.real();
        z *= rot;
      }
    }
  }
  return u;
}

// --- the arrival study ---------------------------------------------------------

std::array<int, 3> receiver_offset(const Vec3 &d_in, double r) {
  const Vec3 x = r * d_in.normalized();
  std::array<int, 3> o;
  for (int q = 0; q < 3; ++q)
    o[q] = int(std::lround(x[q]));
  if ((o[0] + o[1] + o[2]) % 2 != 0) {
    // Move the coordinate rounded furthest back towards the exact point.
    int worst = 0;
    for (int q = 1; q < 3; ++q)
      if (std::abs(x[q] - o[q]) > std::abs(x[worst] - o[worst]))
        worst = q;
    o[worst] += x[worst] >= o[worst] ? 1 : -1;
  }
  return o;
}

std::array<SheetPrediction, 3> predict_arrivals(const RaySolver &rays,
                                                const LatticeDispersion &lattice, const Vec3 &x,
                                                const Vec3 &force, const ArrivalOptions &opt) {
  const double R = x.norm();
  const Vec3 d = x / R;
  const double hw = opt.half_window > 0 ? opt.half_window : 0.3 / opt.f0;
  std::array<RaySheet, 3> sheets;
  for (int s = 0; s < 3; ++s)
    sheets[s] = rays.solve(d, s);
  // Continuum and lattice delays of every wave along d, once. The lattice's
  // phase velocity is smooth in omega: every 6th frequency, linearly between.
  const TraceModel base = trace_model(opt.f0, opt.t0);
  const std::size_t nw = base.omega.size(), stride = 6;
  struct Wave {
    const RayArrival *a;
    std::vector<double> cont, lat;
  };
  std::vector<Wave> waves;
  for (int s = 0; s < 3; ++s)
    for (const RayArrival &a : sheets[s].arrivals) {
      Wave w{&a, std::vector<double>(nw, R * a.slowness), std::vector<double>(nw, NAN)};
      std::vector<std::size_t> knots;
      for (std::size_t k = 0; k < nw; k += stride)
        knots.push_back(k);
      if (knots.back() != nw - 1)
        knots.push_back(nw - 1);
      std::vector<double> ratio(knots.size()); // v_continuum / v_lattice, NaN: none
      for (std::size_t q = 0; q < knots.size(); ++q) {
        const double vl = lattice.phase_velocity(a.wave.n, s, base.omega[knots[q]]);
        ratio[q] = vl > 0 ? a.wave.v / vl : NAN;
      }
      for (std::size_t q = 0; q + 1 < knots.size(); ++q)
        for (std::size_t k = knots[q]; k <= knots[q + 1]; ++k) {
          const double f = double(k - knots[q]) / double(knots[q + 1] - knots[q]);
          // Frequencies without a lattice wave stay NaN: the model leaves them out.
          w.lat[k] = R * a.slowness * ((1 - f) * ratio[q] + f * ratio[q + 1]);
        }
      waves.push_back(std::move(w));
    }

  std::array<SheetPrediction, 3> out;
  for (int s = 0; s < 3; ++s) {
    SheetPrediction &p = out[s];
    p.sheet = s;
    p.x = x;
    p.rays = sheets[s];
    if (p.rays.arrivals.empty()) {
      p.excluded = "no phase direction radiates along d";
      continue;
    }
    const RayArrival &first = p.rays.arrivals.front();
    p.e = first.wave.e;
    p.quarter_turns = first.quarter_turns;
    p.t_continuum = R * first.slowness;
    p.window_end = p.t_continuum + opt.t0 + hw + kTemplateEnd / opt.f0;
    const bool tensor = force.norm() == 0.0;
    p.force = tensor ? p.e : Vec3(force.normalized());
    // Project on e with the sign that makes this wave's pulse upright.
    p.projection = p.e.dot(p.force) < 0 ? Vec3(-p.e) : p.e;
    if (p.rays.arrivals.size() > 1 && !opt.isolated_branches) {
      std::ostringstream m;
      m << "cusp: " << p.rays.arrivals.size() << " phase directions radiate along d";
      p.excluded = m.str();
    } else if (first.wave.gap < rays.options().singular_gap) {
      p.excluded =
          "near-singular: phase velocity " + percent(first.wave.gap) + " from the next sheet's";
    } else if (!tensor && std::abs(p.e.dot(p.force)) < opt.min_excitation) {
      p.excluded = "weakly excited: |e.F| = " + std::to_string(std::abs(p.e.dot(p.force)));
    }
    // Model traces of projection . u for the force: every wave along d.
    TraceModel cont = base, lat = base;
    for (const Wave &w : waves) {
      ModelArrival m;
      m.weight = p.projection.dot(w.a->wave.e) * w.a->wave.e.dot(p.force) * w.a->amplitude / R;
      m.quarter_turns = w.a->quarter_turns;
      m.delay = w.cont;
      cont.arrivals.push_back(m);
      m.delay = w.lat;
      lat.arrivals.push_back(m);
    }
    const double reach = hw + kTemplateEnd / opt.f0 + 2 * opt.dt;
    const int first_s = int(std::floor((p.t_continuum + opt.t0 - reach) / opt.dt));
    const int last_s = int(std::ceil((p.t_continuum + opt.t0 + reach) / opt.dt)) + 1;
    const auto uc = synthesise(cont, opt.dt, last_s + 1, first_s, last_s + 1);
    const auto ul = synthesise(lat, opt.dt, last_s + 1, first_s, last_s + 1);
    const Pick pc = pick_arrival(uc, opt.dt, opt.f0, opt.t0, p.quarter_turns, p.t_continuum, hw);
    const Pick pl = pick_arrival(ul, opt.dt, opt.f0, opt.t0, p.quarter_turns, p.t_continuum, hw);
    p.model_first = std::max(0, first_s);
    p.model_continuum.assign(uc.begin() + p.model_first, uc.end());
    p.model_lattice.assign(ul.begin() + p.model_first, ul.end());
    p.interference = pc.ok ? pc.lag / p.t_continuum - 1.0 : NAN;
    p.t_lattice = pl.ok ? pl.lag : NAN;
    // Caustics and singular points near d: the far-field rays miss them, but
    // a finite-frequency wave spreads about (k R)^(-2/3) rad beyond a fold
    // (the Airy function's width), and the lattice's dispersion moves them.
    const double reach_t = hw + (kTemplateEnd + 1.0) / opt.f0;
    for (int s2 = 0; s2 < 3; ++s2)
      for (const NearMiss &m : sheets[s2].misses) {
        if (std::abs(R * m.slowness - p.t_continuum) > reach_t)
          continue;
        const double width = std::pow(2 * M_PI * opt.f0 / m.wave.v * R, -2.0 / 3.0);
        if (m.angle / width < p.caustic_ratio) {
          p.caustic_ratio = m.angle / width;
          std::ostringstream c;
          c.precision(3);
          c << sheet_name(s2)
            << (m.wave.gap < rays.options().singular_gap ? " singular point " : " caustic ")
            << m.angle * 180 / M_PI << " deg away";
          p.caustic = c.str();
        }
      }
    if (p.excluded.empty() && !(std::abs(p.interference) <= opt.max_interference))
      p.excluded = "overlap: the other waves bias the pick by " + percent(p.interference);
    if (p.excluded.empty() && opt.box[0] > 0) {
      const double img = image_arrival(x, opt.box, opt.v_max);
      if (p.window_end > img) {
        std::ostringstream m;
        m.precision(4);
        m << "periodic image: arrives at " << img << " s, before the window ends at "
          << p.window_end << " s";
        p.excluded = m.str();
      }
    }
    if (p.excluded.empty() && !pl.ok)
      p.excluded = "the lattice model has no pick in the window";
  }
  return out;
}

double picked_travel_time(const std::vector<double> &trace, const SheetPrediction &p,
                          const ArrivalOptions &opt) {
  const double hw = opt.half_window > 0 ? opt.half_window : 0.3 / opt.f0;
  const Pick pk = pick_arrival(trace, opt.dt, opt.f0, opt.t0, p.quarter_turns, p.t_continuum, hw);
  return pk.ok ? pk.lag : NAN;
}

namespace {

// Normalised correlation and amplitude of trace against model (sample
// model_first + q holds model[q]) under the template's taper about
// t0 + centre.
WaveformMatch match_window(const std::vector<double> &trace, int trace_first,
                           const std::vector<double> &model, int model_first, double centre,
                           const ArrivalOptions &opt) {
  WaveformMatch w;
  if (!std::isfinite(centre))
    return w;
  double mm = 0, ll = 0, ml = 0;
  for (std::size_t q = 0; q < model.size(); ++q) {
    const int s = model_first + int(q);
    if (s - trace_first < 0 || s - trace_first >= int(trace.size()))
      continue;
    const double taper = template_taper((s * opt.dt - opt.t0 - centre) * opt.f0);
    const double m = taper * trace[s - trace_first], l = taper * model[q];
    mm += m * m;
    ll += l * l;
    ml += m * l;
  }
  if (mm > 0 && ll > 0) {
    w.correlation = ml / std::sqrt(mm * ll);
    w.amplitude = ml / ll;
  }
  return w;
}

std::string correlation_text(const char *what, double c, double min, const SheetPrediction &p) {
  std::ostringstream w;
  w.precision(3);
  w << what << ": correlation with the far-field model " << c << " < " << min;
  if (!p.caustic.empty())
    w << " (nearest caustic or singular point arriving in the window: " << p.caustic << ")";
  return w.str();
}

} // namespace

ArrivalMeasurement measure_arrival(const std::vector<double> &trace, const SheetPrediction &p,
                                   const ArrivalOptions &opt, const PlaneWaveGreen *exact) {
  ArrivalMeasurement m;
  m.excluded = p.excluded;
  if (p.rays.arrivals.empty())
    return m;
  m.t_measured = picked_travel_time(trace, p, opt);
  m.match = match_window(trace, 0, p.model_lattice, p.model_first, p.t_lattice, opt);
  if (exact) {
    const int last = p.model_first + int(p.model_continuum.size());
    const auto u =
        exact->response(p.x, p.projection, p.force, opt.f0, opt.t0, opt.dt, p.model_first, last);
    m.t_exact = picked_travel_time(u, p, opt);
    m.exact_match = match_window(u, 0, p.model_continuum, p.model_first, p.t_continuum, opt);
  }
  if (!m.excluded.empty())
    return m;
  if (exact && !(m.exact_match.correlation >= opt.min_correlation))
    m.excluded = correlation_text("finite frequency: the exact continuum waveform's",
                                  m.exact_match.correlation, opt.min_correlation, p);
  else if (!std::isfinite(m.t_measured))
    m.excluded = "no correlation maximum in the window";
  else if (!(m.match.correlation >= opt.min_correlation))
    m.excluded = correlation_text("lattice waveform: the lattice trace's", m.match.correlation,
                                  opt.min_correlation, p);
  return m;
}

StokesPickErrors stokes_pick_errors(double vp, double vs, double rho, const std::vector<Vec3> &x,
                                    double f0, double t0, double dt, double half_window) {
  StokesPickErrors out;
  auto force = [&](double t) { return ricker_wavelet(t, f0, t0); };
  const double reach = half_window + kTemplateEnd / f0 + 2 * dt;
  for (const Vec3 &xr : x) {
    const double r = xr.norm();
    const Vec3 d = xr / r;
    const Vec3 f = d.cross(std::abs(d[2]) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX()).normalized();
    for (int wave = 0; wave < 2; ++wave) {
      const double t = r / (wave == 0 ? vp : vs);
      const Vec3 F = wave == 0 ? d : f;
      const int last = int(std::ceil((t + t0 + reach) / dt)) + 1;
      std::vector<double> trace(last + 1, 0.0);
      for (int s = std::max(0, int(std::floor((t + t0 - reach) / dt))); s <= last; ++s) {
        const auto u = stokes_point_force({xr[0], xr[1], xr[2]}, {F[0], F[1], F[2]}, vp, vs, rho,
                                          force, s * dt);
        trace[s] = F.dot(Vec3(u[0], u[1], u[2]));
      }
      const Pick pk = pick_arrival(trace, dt, f0, t0, 0, t, half_window);
      (wave == 0 ? out.p : out.s).push_back(pk.ok ? pk.lag / t - 1.0 : NAN);
    }
  }
  return out;
}

PlaneWaveGreen::PlaneWaveGreen(const Medium &m, int directions) : rho_(m.rho), C_(m.C) {
  n_ = sphere_directions(directions);
  v_.resize(3 * n_.size());
  e_.resize(9 * n_.size());
  for (std::size_t i = 0; i < n_.size(); ++i) {
    Eigen::SelfAdjointEigenSolver<Mat3> eig(christoffel(m.C, n_[i]) / m.rho);
    for (int s = 0; s < 3; ++s) {
      v_[3 * i + s] = float(std::sqrt(std::max(0.0, eig.eigenvalues()[s])));
      for (int q = 0; q < 3; ++q)
        e_[9 * i + 3 * s + q] = float(eig.eigenvectors()(q, s));
    }
  }
}

std::vector<double> PlaneWaveGreen::response(const Vec3 &x, const Vec3 &p, const Vec3 &F, double f0,
                                             double t0, double dt, int first, int last) const {
  const double bin = dt / 8;
  double tmax = 0;
  for (float v : v_)
    tmax = std::max(tmax, x.norm() / v);
  const std::size_t nb = std::size_t(tmax / bin) + 3;
  std::vector<double> hist(nb, 0.0);
  for (std::size_t i = 0; i < n_.size(); ++i) {
    const double nx = n_[i].dot(x);
    if (nx <= 0)
      continue;
    for (int s = 0; s < 3; ++s) {
      const float *e = &e_[9 * i + 3 * s];
      const double v = v_[3 * i + s];
      const double w = (p[0] * e[0] + p[1] * e[1] + p[2] * e[2]) *
                       (F[0] * e[0] + F[1] * e[1] + F[2] * e[2]) / (v * v * v);
      const double b = nx / v / bin;
      const std::size_t k = std::size_t(b);
      const double frac = b - k;
      hist[k] += (1 - frac) * w;
      hist[k + 1] += frac * w;
    }
  }
  // f'(t) of the Ricker, and the quadrature weight 4 pi / N of each direction.
  const double c = -(4 * M_PI / n_.size()) / (8 * M_PI * M_PI * rho_), b0 = M_PI * f0;
  const int reach = int(std::ceil(2.0 / f0 / bin)); // f' < 1e-15 beyond 2/f0
  // The plane waves with n.x = 0 deliver f(t) itself; causality removes it
  // through the term the integration by parts leaves on that great circle:
  // + f(t) / (8 pi^2 rho |x|) sum_m oint (p.e_m)(e_m.F) / v_m^2 = f(t) / (8 pi^2 |x|) oint
  // p.Gamma^-1.F.
  const Vec3 d = x.normalized();
  const Vec3 t1 = d.cross(std::abs(d[0]) < 0.6 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
  const Vec3 t2 = d.cross(t1);
  const int nc = 2048;
  double ring = 0;
  for (int q = 0; q < nc; ++q) {
    const double phi = 2 * M_PI * q / nc;
    const Vec3 n = std::cos(phi) * t1 + std::sin(phi) * t2;
    ring += p.dot(christoffel(C_, n).ldlt().solve(F)) * (2 * M_PI / nc);
  }
  ring /= 8 * M_PI * M_PI * x.norm();
  std::vector<double> u(std::max(0, last), 0.0);
  for (int s = std::max(0, first); s < last; ++s) {
    const double t = s * dt - t0;
    const long centre = long(std::floor(t / bin));
    double sum = 0;
    for (long k = std::max(0L, centre - reach); k <= std::min(long(nb) - 1, centre + reach); ++k) {
      const double xk = b0 * (t - k * bin);
      sum += hist[k] * b0 * (4 * xk * xk * xk - 6 * xk) * std::exp(-xk * xk);
    }
    u[s] = c * sum + ring * ricker_wavelet(s * dt, f0, t0);
  }
  return u;
}

double image_arrival(const Vec3 &x, const std::array<double, 3> &L, double v_max) {
  double best = INFINITY;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int k = -2; k <= 2; ++k) {
        if (i == 0 && j == 0 && k == 0)
          continue;
        const Vec3 img(i * L[0], j * L[1], k * L[2]);
        best = std::min(best, (x - img).norm() / v_max);
      }
  return best;
}

} // namespace dlm
