#include "dlm/verify/continuum.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace dlm {

namespace {

// Gauss-Legendre nodes and weights on [0, 1].
constexpr int kNodes = 6;
constexpr double kNode[kNodes] = {0.033765242898423986, 0.16939530676686776, 0.38069040695840156,
                                  0.61930959304159849,  0.83060469323313224, 0.96623475710157603};
constexpr double kWeight[kNodes] = {0.085662246189585178, 0.18038078652406930,
                                    0.23395696728634552,  0.23395696728634552,
                                    0.18038078652406930,  0.085662246189585178};

// g at the quadrature nodes of every output interval [s dt, (s+1) dt].
std::vector<double> sample_nodes(const std::function<double(double)> &g, double dt, int samples) {
  std::vector<double> gq(std::size_t(samples) * kNodes);
  for (int s = 0; s < samples; ++s)
    for (int q = 0; q < kNodes; ++q)
      gq[std::size_t(s) * kNodes + q] = g((s + kNode[q]) * dt);
  return gq;
}

// h(w, s dt) = Im(e^{i w t} G(t)) / w with G(t) = int_0^t g e^{-i w tau},
// accumulated over `sub` quadrature intervals per output interval (gq holds
// g on the fine intervals of length dt / sub); w = 0: h = t int g - int tau g.
void oscillate(double omega, const std::vector<double> &gq, double dt, int samples, int sub,
               double *h) {
  const double hdt = dt / sub;
  const long fine = long(samples) * sub;
  if (omega == 0.0) {
    double A = 0, B = 0;
    for (long s = 0; s < fine; ++s) {
      if (s % sub == 0)
        h[s / sub] = s * hdt * A - B;
      for (int q = 0; q < kNodes; ++q) {
        const double gw = gq[std::size_t(s) * kNodes + q] * kWeight[q] * hdt;
        A += gw;
        B += gw * (s + kNode[q]) * hdt;
      }
    }
    return;
  }
  using C = std::complex<double>;
  C p[kNodes];
  for (int q = 0; q < kNodes; ++q)
    p[q] = kWeight[q] * hdt * std::polar(1.0, -omega * kNode[q] * hdt);
  const C step = std::polar(1.0, -omega * hdt);
  C z = 1.0, G = 0.0; // z = e^{-i w t_s}
  for (long s = 0; s < fine; ++s) {
    if (s % sub == 0)
      h[s / sub] = (std::conj(z) * G).imag() / omega;
    C inc = 0.0;
    for (int q = 0; q < kNodes; ++q)
      inc += gq[std::size_t(s) * kNodes + q] * p[q];
    G += z * inc;
    z *= step;
    if ((s & 255) == 255) // keep |z| = 1 over long records
      z /= std::abs(z);
  }
}

// Quadrature intervals per output interval so that w dt / sub <= 0.5, where
// 6-node Gauss-Legendre is exact to ~1e-13 for the oscillating factor.
int subdivisions(double omega_max, double dt) {
  return std::max(1, int(std::ceil(omega_max * dt / 0.5)));
}

} // namespace

std::vector<double> oscillator_response(double omega, const std::function<double(double)> &g,
                                        double dt, int samples) {
  std::vector<double> h(samples);
  const int sub = subdivisions(omega, dt);
  oscillate(omega, sample_nodes(g, dt / sub, samples * sub), dt, samples, sub, h.data());
  return h;
}

Seismograms periodic_box_response(const PeriodicBox &box,
                                  const std::vector<std::array<double, 3>> &receivers,
                                  const std::function<double(double)> &g, double dt, int samples) {
  if (!(box.sigma > 0) || !(box.tolerance > 0 && box.tolerance < 1))
    throw std::invalid_argument("periodic_box_response: sigma must be > 0, tolerance in (0, 1)");
  for (double L : box.length)
    if (!(L > 0))
      throw std::invalid_argument("periodic_box_response: box lengths must be > 0");
  const double kcut = std::sqrt(-2.0 * std::log(box.tolerance)) / box.sigma;
  const double rho = box.medium.rho;
  const double volume = box.length[0] * box.length[1] * box.length[2];
  int nmax[3];
  for (int a = 0; a < 3; ++a)
    nmax[a] = int(std::ceil(kcut * box.length[a] / (2 * M_PI)));
  // Half of k space: k and -k give complex-conjugate terms (2 Re).
  std::vector<std::array<int, 3>> ks;
  for (int n1 = 0; n1 <= nmax[0]; ++n1)
    for (int n2 = -nmax[1]; n2 <= nmax[1]; ++n2)
      for (int n3 = -nmax[2]; n3 <= nmax[2]; ++n3) {
        if (n1 == 0 && (n2 < 0 || (n2 == 0 && n3 < 0)))
          continue;
        const double k[3] = {2 * M_PI * n1 / box.length[0], 2 * M_PI * n2 / box.length[1],
                             2 * M_PI * n3 / box.length[2]};
        if (k[0] * k[0] + k[1] * k[1] + k[2] * k[2] <= kcut * kcut)
          ks.push_back({n1, n2, n3});
      }
  const int nrec = int(receivers.size());
  Seismograms out;
  out.receivers = nrec;
  out.samples = samples;
  out.dt = dt;
  out.modes = long(ks.size());
  out.u.assign(std::size_t(nrec) * 3 * samples, 0.0);
  // The fastest mode sets the quadrature's subdivision.
  double vmax = 0;
  for (const Vec3 &d : sphere_directions(2000))
    vmax = std::max(vmax, christoffel_velocities(box.medium, d)[2]);
  const int sub = subdivisions(1.05 * vmax * kcut, dt);
  const std::vector<double> gq = sample_nodes(g, dt / sub, samples * sub);
  const long nk = long(ks.size());
#pragma omp parallel
  {
    std::vector<double> acc(out.u.size(), 0.0), h(samples);
    std::vector<double> coef(std::size_t(nrec) * 3);
#pragma omp for schedule(dynamic, 64)
    for (long ik = 0; ik < nk; ++ik) {
      const auto &n = ks[ik];
      const Vec3 k(2 * M_PI * n[0] / box.length[0], 2 * M_PI * n[1] / box.length[1],
                   2 * M_PI * n[2] / box.length[2]);
      const double k2 = k.squaredNorm();
      const double amp =
          (k2 == 0 ? 1.0 : 2.0) * std::exp(-0.5 * k2 * box.sigma * box.sigma) / (rho * volume);
      Mat3 modes = Mat3::Identity();
      Vec3 w2 = Vec3::Zero();
      if (k2 > 0) {
        Eigen::SelfAdjointEigenSolver<Mat3> es(christoffel(box.medium.C, k.normalized()) * k2);
        modes = es.eigenvectors();
        w2 = es.eigenvalues().cwiseMax(0.0) / rho;
      }
      for (int m = 0; m < 3; ++m) {
        const Vec3 e = modes.col(m);
        const double ef = e.dot(box.force);
        oscillate(std::sqrt(w2[m]), gq, dt, samples, sub, h.data());
        for (int r = 0; r < nrec; ++r) {
          const double phase = k[0] * (receivers[r][0] - box.source[0]) +
                               k[1] * (receivers[r][1] - box.source[1]) +
                               k[2] * (receivers[r][2] - box.source[2]);
          const double c = amp * std::cos(phase) * ef;
          for (int q = 0; q < 3; ++q)
            coef[std::size_t(r) * 3 + q] = c * e[q];
        }
        for (std::size_t rc = 0; rc < coef.size(); ++rc) {
          double *dst = acc.data() + rc * samples;
          const double c = coef[rc];
          for (int s = 0; s < samples; ++s)
            dst[s] += c * h[s];
        }
      }
    }
#pragma omp critical
    for (std::size_t i = 0; i < acc.size(); ++i)
      out.u[i] += acc[i];
  }
  return out;
}

std::vector<GaussianSiteWeight> gaussian_site_weights(const std::array<int, 3> &centre,
                                                      double sigma, double a,
                                                      const std::array<int, 3> &points) {
  const int reach = int(std::ceil(6 * sigma / a));
  for (int q = 0; q < 3; ++q)
    if (2 * reach + 1 > points[q])
      throw std::invalid_argument("gaussian_site_weights: the Gaussian does not fit the box");
  // Each site stands for the volume 2 a^3 of the FCC cell it owns.
  const double norm = 2 * a * a * a / std::pow(2 * M_PI * sigma * sigma, 1.5);
  std::vector<GaussianSiteWeight> w;
  for (int di = -reach; di <= reach; ++di)
    for (int dj = -reach; dj <= reach; ++dj)
      for (int dk = -reach; dk <= reach; ++dk) {
        if (((centre[0] + di + centre[1] + dj + centre[2] + dk) & 1) != 0)
          continue;
        const double d2 = (di * di + dj * dj + dk * dk) * a * a;
        const std::array<int, 3> c{centre[0] + di, centre[1] + dj, centre[2] + dk};
        std::array<int, 3> site;
        for (int q = 0; q < 3; ++q)
          site[q] = ((c[q] % points[q]) + points[q]) % points[q];
        w.push_back({site, norm * std::exp(-0.5 * d2 / (sigma * sigma))});
      }
  return w;
}

} // namespace dlm
