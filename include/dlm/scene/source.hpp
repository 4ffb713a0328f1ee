// Point sources and receivers between sites: spreading and interpolation
// weights on the FCC sites, and source time functions.
//
// Spreading rule (documented, tested): trilinear weights over the 8 corners
// of the cubic cell of spacing a that holds the point; a corner of odd parity
// is not a site, so its weight is shared equally by its 6 face neighbours
// (all sites). The weights sum to 1 and their centroid is the point itself
// (zeroth and first moments exact). Receivers use the same weights to
// interpolate, so source and receiver are adjoint.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace dlm {

struct SiteWeight {
  std::array<int, 3> site; // cubic index (i, j, k), i + j + k even
  double w;
};

// Weights for the point x (m) on a grid of spacing a with `points` per axis
// and origin; sites outside [0, points) are dropped and the rest renormalised.
std::vector<SiteWeight> spread_weights(const std::array<double, 3> &x, double a,
                                       const std::array<int, 3> &points,
                                       const std::array<double, 3> &origin = {0, 0, 0});

// Moment tensor M (Mxx Myy Mzz Myz Mxz Mxy) as site forces:
// f_s = M grad_x0 w_s(x0), the gradient by central differences over +-a.
// Returns per site the force vector (N per unit of the time function).
struct SiteForce {
  std::array<int, 3> site;
  std::array<double, 3> f;
};
std::vector<SiteForce> moment_forces(const std::array<double, 3> &x, const std::array<double, 6> &M,
                                     double a, const std::array<int, 3> &points,
                                     const std::array<double, 3> &origin = {0, 0, 0});

// Ricker wavelet (1 - 2 pi^2 f0^2 tau^2) exp(-pi^2 f0^2 tau^2), tau = t - t0.
double ricker(double t, double f0, double t0);
// Piecewise-linear interpolation of a sampled time function, 0 outside.
double sampled(double t, const std::vector<double> &ts, const std::vector<double> &vs);

} // namespace dlm
