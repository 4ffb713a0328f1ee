// The stability certificate of a medium on the lattice, and its dispersion.
//
// The semi-discrete lattice m u'' = -K u is stable iff the dynamical matrix
//   D(k) = K_0 + sum_d K_d exp(i k.x_d)
// is positive semi-definite over the whole Brillouin zone. A positive-definite
// C does not guarantee it: strongly anisotropic media can have negative
// eigenvalues at the zone edge, growing exponentially at any time step.
// Verlet (central difference) is then stable for dt < 2 sqrt(m / lambda_max).
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <string>
#include <vector>

namespace dlm {

// Hermitian 3x3 dynamical matrix (N/m) at wavevector k (1/m).
Eigen::Matrix3cd dynamical_matrix(const Stencil &st, double spacing, const Vec3 &k);
// Its eigenvalues, ascending (the imaginary part vanishes by symmetry).
Vec3 dynamical_eigenvalues(const Stencil &st, double spacing, const Vec3 &k);

struct Certificate {
  bool stable = false;
  double lambda_max = 0.0;      // largest eigenvalue of D over the zone, N/m
  double min_eig_ratio = 0.0;   // smallest eigenvalue / lambda_max (>= ~0 if stable)
  Vec3 k_at_min = Vec3::Zero(); // wavevector of the smallest eigenvalue, 1/m
  Vec3 k_at_max = Vec3::Zero();
  double growth_rate = 0.0; // 1/s, sqrt(-lambda_min/m) when unstable
  double mass = 0.0;        // kg, rho * 2 a^3
  double dt_max = 0.0;      // s, 2 sqrt(m / lambda_max)
  double vp_max = 0.0;      // fastest qP phase velocity of C, m/s
  double courant = 0.0;     // vp_max * dt_max / a
  int scan_points = 0;
  std::string verdict; // one line for people
};

struct CertificateOptions {
  int grid = 16; // per axis over the cube [-pi/a, pi/a)^3 (contains the zone)
};

// Scans D(k) on the grid plus the FCC high-symmetry points (Gamma excluded)
// and refines the extremes locally.
Certificate certify(const Medium &m, const StiffnessInversion &inv, const Coefficients &c,
                    const CertificateOptions &opt = {});

// Throws InputError if the certificate says the medium is lattice-unstable;
// the message says that C itself is positive definite.
void require_stable(const Certificate &cert, const std::string &field = "medium");

struct PhaseError {
  double ppw = 0.0;      // points (spacings a) per wavelength
  Vec3 max_abs{0, 0, 0}; // signed error of largest magnitude, per wave type
  Vec3 mean{0, 0, 0};    // mean signed relative error, per wave type
  Vec3 min{0, 0, 0};
  Vec3 max{0, 0, 0};
};
// Relative phase-velocity error of the semi-discrete lattice against the
// Christoffel velocities, at wavelength ppw * a, over `directions` directions.
// Wave types are indexed 0 = qS2 (slow), 1 = qS1, 2 = qP.
PhaseError phase_error(const Medium &m, const StiffnessInversion &inv, const Coefficients &c,
                       double ppw, int directions = 2000);

} // namespace dlm
