// The springs of the DLM lattice unit, with their linearised gradients.
//
// Every spring has a linearised "stretch" delta = sum_l s_l . u(site_l) over
// its 2 (linear) or 3 (angular) sites, and energy 1/2 c delta^2 (paper eq. 2):
//   linear bond 0 -> d:   delta = n . (u_d - u_0),  n = d/|d|,  c = k [N/m]
//   angle j-0-k (pivot 0): delta = d(cos theta),
//       s_j = R_k/(|R_j||R_k|) - cos(theta0) R_j/|R_j|^2,   c = b [J]
//   (the paper's s_kj = (R_k x R_j) x R_j / (|R_k||R_j|^3) is -s_j; the sign
//    cancels in the energy), and s_0 = -(s_j + s_k).
// Translation invariance is sum_l s_l = 0; rigid-rotation invariance holds
// because no length or angle changes under an infinitesimal rotation.
//
// 21 coefficient groups, one stiffness each (see StiffnessInversion):
//   0..5   linear springs, one per antipodal pair of nearest-neighbour bonds
//          (the paper's k01, k02, k03, k04, k07, k09);
//   6..17  hexagonal angles, pi/3, 3 antipodal pairs in each of the 4 planes
//          normal to the body diagonals (the paper's b_h1..b_h4, 1..3);
//   18..20 planar angles, pi/2, between adjacent nearest neighbours in the
//          xy, xz and yz planes, 4 per plane (the paper's b_xy, b_xz, b_yz).
// Ownership: a particle owns one bond of each antipodal pair (6 bonds) and
// every angle pivoted on it (24 hexagonal + 12 planar), so that summing owned
// springs over particles counts every spring exactly once.
#pragma once

#include "dlm/core/linalg.hpp"
#include "dlm/lattice/lattice.hpp"

#include <array>
#include <string>
#include <vector>

namespace dlm {

inline constexpr int kCoefficientCount = 21;
inline constexpr int kLinearGroups = 6;
inline constexpr int kHexGroups = 12;
inline constexpr int kPlanarGroups = 3;
inline constexpr int kFirstHexGroup = kLinearGroups;
inline constexpr int kFirstPlanarGroup = kLinearGroups + kHexGroups;

enum class SpringKind { Linear, HexAngle, PlanarAngle };

struct Spring {
  SpringKind kind = SpringKind::Linear;
  int group = 0;                // coefficient index 0..20
  int sites = 2;                // 2 for a bond, 3 for an angle
  std::array<Offset, 3> site{}; // relative to the owner; site[0] is the
                                // owner (bond start, or angle pivot)
  std::array<Vec3, 3> s{};      // d(delta)/d(u(site[l])), for spacing a
};

// Names of the 21 coefficient groups, e.g. "k[110]", "b_h[111][2-1-1]", "b_xy".
const std::array<std::string, kCoefficientCount> &coefficient_names();
SpringKind group_kind(int group);

// All springs owned by one particle (6 + 24 + 12 = 42), for spacing a.
class SpringSet {
public:
  explicit SpringSet(double spacing);

  double spacing() const { return a_; }
  double volume_per_particle() const { return 2.0 * a_ * a_ * a_; }
  const std::vector<Spring> &springs() const { return springs_; }

  // delta of a spring under a homogeneous displacement gradient G
  // (u(x) = G x): one row per spring.
  double stretch(const Spring &sp, const Mat3 &grad) const;

  // 6-vector g with delta = g . eps for the engineering Voigt strain
  // eps = (e_xx, e_yy, e_zz, 2e_yz, 2e_xz, 2e_xy).
  Vec6 strain_gradient(const Spring &sp) const;

private:
  double a_;
  std::vector<Spring> springs_;
};

// The homogeneous lattice operator as 3x3 blocks: the force on a site is
// f_0 = -sum_d K_d u_d over d in {0} and the 18 stencil offsets, with
// coefficients c (in SI units) for every group.
struct Stencil {
  Mat3 self = Mat3::Zero();                    // K_0
  std::array<Mat3, kStencilCount> neighbour{}; // K_d, d = stencil_offsets()
};
Stencil build_stencil(const SpringSet &set, const std::array<double, kCoefficientCount> &c);

} // namespace dlm
