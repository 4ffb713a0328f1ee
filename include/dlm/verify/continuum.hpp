// The exact continuum solution on a periodic box, mode by mode: the
// reference for the lattice in anisotropic media.
//
// A force F g(t) spread as a Gaussian of width sigma about x_s in a
// homogeneous medium on a box periodic in all three axes. For each
// wavevector k = 2 pi (n1/Lx, n2/Ly, n3/Lz) the Christoffel problem
// C:kk e = rho w^2 e gives three modes, each a forced oscillator
//   rho u'' + rho w^2 u = (e . F) exp(-k^2 sigma^2 / 2) / V g(t),
// whose response h(w, t) = int_0^t g(tau) sin(w (t - tau)) / w dtau is
// integrated exactly for the given g up to Gauss-Legendre quadrature
// (6 nodes on intervals with w dt <= 0.5: machine precision for smooth g). The sum
// over k stops where the Gaussian factor falls below `tolerance`; k = 0 (the
// box's rigid motion under the net force) is included, so the sum is the
// whole periodic solution, images and all.
#pragma once

#include "dlm/core/medium.hpp"

#include <array>
#include <functional>
#include <vector>

namespace dlm {

struct PeriodicBox {
  Medium medium;
  std::array<double, 3> length{0, 0, 0}; // m
  std::array<double, 3> source{0, 0, 0}; // m
  Vec3 force = Vec3::Zero();             // N per unit of the time function
  double sigma = 0.0;                    // m, Gaussian width of the force density
  double tolerance = 1e-9;               // spectral cut on exp(-k^2 sigma^2 / 2)
};

struct Seismograms {
  int receivers = 0, samples = 0;
  double dt = 0.0;
  long modes = 0;        // wavevectors summed (k and -k counted once)
  std::vector<double> u; // m, [receiver][component][sample], t = sample * dt
  double at(int r, int c, int s) const { return u[(std::size_t(r) * 3 + c) * samples + s]; }
};

// u(x_r, s dt) for s < samples at each receiver position (m).
Seismograms periodic_box_response(const PeriodicBox &box,
                                  const std::vector<std::array<double, 3>> &receivers,
                                  const std::function<double(double)> &g, double dt, int samples);

// The forced oscillator u'' + w^2 u = g(t), u(0) = u'(0) = 0, sampled at
// t = s dt (w = 0 allowed): the per-mode kernel, exposed for its own test.
std::vector<double> oscillator_response(double omega, const std::function<double(double)> &g,
                                        double dt, int samples);

// The Gaussian force density of PeriodicBox sampled on the lattice sites
// (cubic index points with i + j + k even, spacing a, n points per axis,
// periodic, minimum image): the fraction of F each site receives.
struct GaussianSiteWeight {
  std::array<int, 3> site;
  double w;
};
std::vector<GaussianSiteWeight> gaussian_site_weights(const std::array<int, 3> &centre,
                                                      double sigma, double a,
                                                      const std::array<int, 3> &points);

} // namespace dlm
