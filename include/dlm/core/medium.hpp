// Elastic media: a 6x6 stiffness in standard Voigt order and a density.
//
// Standard Voigt order is xx, yy, zz, yz, xz, xy. The paper (its eq. 30) uses
// xx, yy, zz, xy, xz, yz: the same 36 numbers read in the two orders are two
// different media, so every input says which order it is in.
#pragma once

#include "dlm/core/input_error.hpp"
#include "dlm/core/linalg.hpp"

#include <string>
#include <vector>

namespace dlm {

enum class VoigtOrder { Standard, Paper };
VoigtOrder parse_voigt_order(const std::string &s); // "voigt" | "paper"

struct Medium {
  Mat6 C = Mat6::Zero(); // Pa, standard Voigt order
  double rho = 0.0;      // kg/m^3
  std::string label;
};

// Reorders a 6x6 matrix given in `from` order into standard Voigt order.
Mat6 to_standard_voigt(const Mat6 &c, VoigtOrder from);
Mat6 from_standard_voigt(const Mat6 &c, VoigtOrder to);

Medium isotropic(double vp, double vs, double rho);
// Thomsen (1986) VTI with symmetry axis z, then the axis tilted by tilt_deg
// from z towards x (rotation about y) and azimuth_deg about z.
Medium vti_thomsen(double vp0, double vs0, double rho, double epsilon, double delta, double gamma,
                   double tilt_deg = 0.0, double azimuth_deg = 0.0);
// The triclinic tensor of Igel, Mora & Riollet (1995) as printed in the
// paper's eq. 34, read in `order`, scaled so that C33 = rho vp^2 (eq. 33).
Medium igel1995(double vp, double rho, VoigtOrder order);
const Mat6 &igel1995_base(); // the printed numbers, unscaled
// A whitespace-separated 6x6 text file; `unit_scale` multiplies the numbers
// into Pa (1 for Pa, 1e9 for GPa). '#' starts a comment.
Medium from_voigt_file(const std::string &path, double rho, VoigtOrder order,
                       double unit_scale = 1.0);

// Whether c is isotropic: every entry within rel_tol of its largest entry
// from the isotropic tensor of lambda = C12, mu = C44.
bool is_isotropic(const Mat6 &c, double rel_tol);

// Rotates the medium's tensor by the rotation matrix R (C'_ijkl = R R R R C).
Mat6 rotate(const Mat6 &c, const Mat3 &R);

// Throws InputError unless rho > 0 and C is finite, symmetric and positive
// definite; the message names the offending entry or eigenvalue.
void validate(const Medium &m, const std::string &field = "medium");

// The Christoffel matrix Gamma_ik = C_ijkl n_j n_l (Pa) for direction n.
Mat3 christoffel(const Mat6 &c, const Vec3 &n);
// Phase velocities (ascending: qS2, qS1, qP) along the unit direction n.
Vec3 christoffel_velocities(const Medium &m, const Vec3 &n);
// Fastest qP phase velocity over all directions (dense search + refinement).
double max_qp_velocity(const Medium &m);

// Quasi-uniform directions on the unit sphere (Fibonacci lattice).
std::vector<Vec3> sphere_directions(int count);

} // namespace dlm
