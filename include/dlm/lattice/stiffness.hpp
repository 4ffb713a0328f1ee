// The stiffness inversion: from a medium's 21 independent C_ij to the 21
// spring coefficients of the lattice, once per distinct medium, on the host.
//
// The map is built numerically from the SpringSet (never from hand-typed
// formulas): under a homogeneous strain eps the energy of the springs one
// particle owns must equal V_eff * 1/2 eps^T C eps (paper eq. 31), i.e.
//   sum_g c_g M_g = V_eff C,   M_g = sum_{springs n in group g} g_n g_n^T,
// where delta_n = g_n . eps. Its 21 upper-triangle entries form a 21x21
// linear system in the coefficients c_g, solved once.
#pragma once

#include "dlm/core/medium.hpp"
#include "dlm/lattice/springs.hpp"

#include <array>

namespace dlm {

using Coefficients = std::array<double, kCoefficientCount>; // SI: k in N/m, b in J

class StiffnessInversion {
public:
  explicit StiffnessInversion(double spacing);

  double spacing() const { return set_.spacing(); }
  const SpringSet &springs() const { return set_; }

  // The dimensionless 21x21 map for spacing 1 (rows: upper triangle of C in
  // standard Voigt order, (0,0),(0,1),...,(5,5); columns: coefficient groups,
  // each scaled to Pa: k/a for bonds, b/a^3 for angles).
  const Eigen::Matrix<double, 21, 21> &matrix() const { return A_; }
  int rank() const { return rank_; }
  double condition_number() const { return cond_; }

  // Coefficients reproducing C exactly (validates C first).
  Coefficients solve(const Medium &m) const;
  // The C that a set of coefficients represents (standard Voigt, Pa).
  Mat6 reconstruct(const Coefficients &c) const;

private:
  SpringSet set_;
  Eigen::Matrix<double, 21, 21> A_;
  Eigen::FullPivLU<Eigen::Matrix<double, 21, 21>> lu_;
  int rank_ = 0;
  double cond_ = 0.0;
};

} // namespace dlm
