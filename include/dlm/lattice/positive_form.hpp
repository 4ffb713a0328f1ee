// The lattice's energy written as a sum over sites of a positive form.
//
// E = 1/2 sum_x g(x)^T Q g(x), with g(x) the site's 12 arm differences
// (arm n, component c at 3 n + c: u(x + r_n) - u(x), r_n = nearest_offsets())
// and Q = sum over the springs a site owns of c s s^T (36 x 36). With the
// hexagonal angles' negative stiffness Q is indefinite, even for an isotropic
// medium; only the sum over all sites is positive (the certificate). A null
// form N (its plane-wave symbol zero at every k, so that sum_x g^T N g = 0
// for every displacement of compact support) changes no force of the
// lattice, and Q' = Q + N can be positive definite: then the energy is a sum
// of positive terms site by site, which a stretched layer (the PML) can weigh
// site by site and stay positive. Finding N is a small semidefinite problem,
// solved by von Neumann's alternating projections between
// the cone {X >= tau lambda_max(Q) I} and the affine set Q + null forms.
#pragma once

#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <Eigen/Dense>

#include <complex>

namespace dlm {

inline constexpr int kArmComponents = 3 * kNearestCount; // 36

// Q for coefficients c (SI) on the spring set.
Eigen::MatrixXd per_site_form(const SpringSet &set, const Coefficients &c);

// Phi(k) = sum_nm conj(z_n) z_m X_nm, z_n = exp(i k.r_n) - 1 (k in radians
// per index step): the energy per site of u0 exp(i k.x) is 1/2 u0^* Phi u0.
Eigen::Matrix3cd form_symbol(const Eigen::MatrixXd &X, const Eigen::Vector3d &k);

// An orthonormal basis (Frobenius) of the null forms, as columns of
// coordinates (to_form), computed once.
const Eigen::MatrixXd &null_forms();
// The symmetric 36 x 36 matrix of orthonormal coordinates p, and back.
Eigen::MatrixXd to_form(const Eigen::VectorXd &p);
Eigen::VectorXd form_coordinates(const Eigen::MatrixXd &X);

struct PositiveForm {
  Eigen::MatrixXd form; // Q + N
  double smallest = 0;  // its smallest eigenvalue over lambda_max(Q)
  double gap = 0;       // distance to the cone over |Q| at the end (0: reached)
  int iterations = 0;
  bool positive() const { return smallest > 0; }
};
// Q + N with smallest eigenvalue at least tau lambda_max(Q) if the
// projections reach it within max_iterations (stops once the gap is below
// 1e-13).
PositiveForm positive_per_site_form(const Eigen::MatrixXd &Q, double tau = 1e-3,
                                    int max_iterations = 4000);

} // namespace dlm
