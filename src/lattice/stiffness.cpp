#include "dlm/lattice/stiffness.hpp"

namespace dlm {
namespace {

// Scale from the dimensionless column unknown (Pa) to the SI coefficient.
double group_scale(int group, double a) {
  return group_kind(group) == SpringKind::Linear ? a : a * a * a;
}

} // namespace

StiffnessInversion::StiffnessInversion(double spacing) : set_(spacing) {
  // Build at unit spacing: g ~ a for bonds, ~ 1 for angles, V_eff = 2.
  const SpringSet unit(1.0);
  std::array<Mat6, kCoefficientCount> M;
  for (auto &m : M)
    m.setZero();
  for (const auto &sp : unit.springs()) {
    const Vec6 g = unit.strain_gradient(sp);
    M[sp.group] += g * g.transpose();
  }
  const double v_eff = unit.volume_per_particle();
  A_.setZero();
  for (int g = 0; g < kCoefficientCount; ++g) {
    int row = 0;
    for (int p = 0; p < 6; ++p)
      for (int q = p; q < 6; ++q)
        A_(row++, g) = M[g](p, q) / v_eff;
  }
  lu_.compute(A_);
  rank_ = int(lu_.rank());
  // Dynamic size: GCC 12 warns falsely on the fixed-size SVD internals.
  const Eigen::MatrixXd dense = A_;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(dense);
  const auto &sv = svd.singularValues();
  cond_ = sv[20] > 0 ? sv[0] / sv[20] : INFINITY;
}

Coefficients StiffnessInversion::solve(const Medium &m) const {
  validate(m);
  if (rank_ != kCoefficientCount)
    throw std::logic_error("StiffnessInversion: singular map");
  Eigen::Matrix<double, 21, 1> rhs;
  int row = 0;
  for (int p = 0; p < 6; ++p)
    for (int q = p; q < 6; ++q)
      rhs[row++] = m.C(p, q);
  const Eigen::Matrix<double, 21, 1> x = lu_.solve(rhs);
  Coefficients c;
  for (int g = 0; g < kCoefficientCount; ++g)
    c[g] = x[g] * group_scale(g, spacing());
  return c;
}

Mat6 StiffnessInversion::reconstruct(const Coefficients &c) const {
  // Independent of the solve: the energy of the springs at the real spacing.
  Mat6 C = Mat6::Zero();
  for (const auto &sp : set_.springs()) {
    const Vec6 g = set_.strain_gradient(sp);
    C += c[sp.group] * g * g.transpose();
  }
  return C / set_.volume_per_particle();
}

} // namespace dlm
