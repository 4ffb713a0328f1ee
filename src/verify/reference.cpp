#include "dlm/verify/reference.hpp"

#include <cmath>

namespace dlm {

namespace {
// A&R 4.23 from its three time terms: the near-field integral and the P and
// S pulses at their arrival times.
std::array<double, 3> stokes_terms(const std::array<double, 3> &x, const std::array<double, 3> &n,
                                   double vp, double vs, double rho, double near, double fp,
                                   double fs) {
  const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  const double g[3] = {x[0] / r, x[1] / r, x[2] / r};
  std::array<double, 3> u{0, 0, 0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double gg = g[i] * g[j], d = i == j ? 1.0 : 0.0;
      const double Gij = (3 * gg - d) * near / (r * r * r) + gg * fp / (vp * vp * r) -
                         (gg - d) * fs / (vs * vs * r);
      u[i] += Gij * n[j] / (4 * M_PI * rho);
    }
  return u;
}
} // namespace

std::array<double, 3> stokes_point_force(const std::array<double, 3> &x,
                                         const std::array<double, 3> &n, double vp, double vs,
                                         double rho, const std::function<double(double)> &force,
                                         double t, int samples) {
  const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  // Near-field integral by Simpson's rule (samples even).
  const int ns = samples + (samples % 2);
  const double a = r / vp, b = r / vs, h = (b - a) / ns;
  double near = 0.0;
  for (int q = 0; q <= ns; ++q) {
    const double tau = a + q * h;
    const double w = (q == 0 || q == ns) ? 1.0 : (q % 2 ? 4.0 : 2.0);
    near += w * tau * force(t - tau);
  }
  near *= h / 3.0;
  const double fp = force(t - r / vp), fs = force(t - r / vs);
  return stokes_terms(x, n, vp, vs, rho, near, fp, fs);
}

std::array<double, 3> stokes_point_force(const std::array<double, 3> &x,
                                         const std::array<double, 3> &n, double vp, double vs,
                                         double rho, const PulseIntegrals &p,
                                         const PulseIntegrals &s, double t) {
  const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  const double tp = t - r / vp, ts = t - r / vs;
  // int_{r/vp}^{r/vs} tau F(t - tau) dtau by parts, each wave with its own F.
  const double near = (p.twice(tp) + r / vp * p.once(tp)) - (s.twice(ts) + r / vs * s.once(ts));
  const double fp = p.f(tp), fs = s.f(ts);
  return stokes_terms(x, n, vp, vs, rho, near, fp, fs);
}

PulseIntegrals smoothed_ricker(double f0, double t0, double sigma_t) {
  const double s0 = 1.0 / (std::sqrt(2.0) * M_PI * f0);
  const double S2 = s0 * s0 + sigma_t * sigma_t, S = std::sqrt(S2);
  const double A = std::pow(s0 / S, 3);
  // F = -A S^2 d^2/dt^2 exp(-u^2 / (2 S^2)): its integrals are the Gaussian's
  // first derivative and the Gaussian itself (both vanish at -inf).
  PulseIntegrals w;
  w.f = [=](double t) {
    const double u = t - t0;
    return A * (1 - u * u / S2) * std::exp(-u * u / (2 * S2));
  };
  w.once = [=](double t) {
    const double u = t - t0;
    return A * u * std::exp(-u * u / (2 * S2));
  };
  w.twice = [=](double t) {
    const double u = t - t0;
    return -A * S2 * std::exp(-u * u / (2 * S2));
  };
  return w;
}

} // namespace dlm
