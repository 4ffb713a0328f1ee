#include "dlm/lattice/positive_form.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <array>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

namespace dlm {

namespace {
constexpr int kFormCoordinates = kArmComponents * (kArmComponents + 1) / 2; // 666

const std::vector<std::pair<int, int>> &coordinate_pairs() {
  static const std::vector<std::pair<int, int>> pairs = [] {
    std::vector<std::pair<int, int>> p;
    for (int i = 0; i < kArmComponents; ++i)
      for (int j = i; j < kArmComponents; ++j)
        p.emplace_back(i, j);
    return p;
  }();
  return pairs;
}
} // namespace

Eigen::MatrixXd per_site_form(const SpringSet &set, const Coefficients &c) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kArmComponents, kArmComponents);
  for (const Spring &sp : set.springs()) {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(kArmComponents);
    for (int l = 1; l < sp.sites; ++l) {
      int arm = -1;
      for (int n = 0; n < kNearestCount; ++n)
        if (nearest_offsets()[n] == sp.site[l])
          arm = n;
      if (arm < 0)
        throw std::logic_error("per_site_form: a spring arm that is not a nearest-neighbour bond");
      for (int comp = 0; comp < 3; ++comp)
        g[3 * arm + comp] = sp.s[l][comp];
    }
    Q += c[sp.group] * g * g.transpose();
  }
  return Q;
}

Eigen::Matrix3cd form_symbol(const Eigen::MatrixXd &X, const Eigen::Vector3d &k) {
  std::array<std::complex<double>, kNearestCount> z;
  for (int n = 0; n < kNearestCount; ++n) {
    const Offset &r = nearest_offsets()[n];
    z[n] = std::exp(std::complex<double>(0, k[0] * r[0] + k[1] * r[1] + k[2] * r[2])) - 1.0;
  }
  Eigen::Matrix3cd P = Eigen::Matrix3cd::Zero();
  for (int n = 0; n < kNearestCount; ++n)
    for (int m = 0; m < kNearestCount; ++m)
      P += std::conj(z[n]) * z[m] * X.block<3, 3>(3 * n, 3 * m).cast<std::complex<double>>();
  return P;
}

Eigen::MatrixXd to_form(const Eigen::VectorXd &p) {
  Eigen::MatrixXd X(kArmComponents, kArmComponents);
  const auto &pairs = coordinate_pairs();
  for (int q = 0; q < kFormCoordinates; ++q) {
    const auto [i, j] = pairs[q];
    X(i, j) = X(j, i) = i == j ? p[q] : p[q] / std::sqrt(2.0);
  }
  return X;
}

Eigen::VectorXd form_coordinates(const Eigen::MatrixXd &X) {
  Eigen::VectorXd p(kFormCoordinates);
  const auto &pairs = coordinate_pairs();
  for (int q = 0; q < kFormCoordinates; ++q) {
    const auto [i, j] = pairs[q];
    p[q] = i == j ? X(i, i) : std::sqrt(2.0) * X(i, j);
  }
  return p;
}

const Eigen::MatrixXd &null_forms() {
  static const Eigen::MatrixXd Z = [] {
    // The symbol is a trigonometric polynomial in k with frequencies r_m - r_n,
    // r_m and 0 (55 in all): zero at 160 random k (9 real numbers each) means
    // zero everywhere.
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> ud(-M_PI, M_PI);
    const int samples = 160;
    std::vector<Eigen::Vector3d> ks;
    for (int t = 0; t < samples; ++t)
      ks.emplace_back(ud(gen), ud(gen), ud(gen));
    Eigen::MatrixXd A(9 * samples, kFormCoordinates);
    for (int q = 0; q < kFormCoordinates; ++q) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(kFormCoordinates);
      e[q] = 1;
      const Eigen::MatrixXd E = to_form(e);
      for (int t = 0; t < samples; ++t) {
        const Eigen::Matrix3cd S = form_symbol(E, ks[t]);
        int r = 9 * t;
        for (int i = 0; i < 3; ++i)
          for (int j = i; j < 3; ++j) {
            A(r++, q) = S(i, j).real();
            if (i != j)
              A(r++, q) = S(i, j).imag();
          }
      }
    }
    const Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd &sv = svd.singularValues(); // descending
    int rank = 0;
    while (rank < int(sv.size()) && sv[rank] > 1e-10 * sv[0])
      ++rank;
    return Eigen::MatrixXd(svd.matrixV().rightCols(kFormCoordinates - rank));
  }();
  return Z;
}

PositiveForm positive_per_site_form(const Eigen::MatrixXd &Q, double tau, int max_iterations) {
  const Eigen::MatrixXd &Z = null_forms();
  const Eigen::VectorXd q0 = form_coordinates(Q);
  const double scale = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q).eigenvalues().maxCoeff();
  Eigen::VectorXd w = Eigen::VectorXd::Zero(Z.cols());
  PositiveForm out;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::MatrixXd X = to_form(q0 + Z * w);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(X);
    out.form = X;
    out.smallest = es.eigenvalues()[0] / scale;
    out.iterations = it;
    const Eigen::VectorXd lam = es.eigenvalues().cwiseMax(tau * scale);
    const Eigen::MatrixXd Y = es.eigenvectors() * lam.asDiagonal() * es.eigenvectors().transpose();
    out.gap = (Y - X).norm() / Q.norm();
    if (out.gap < 1e-13)
      break;
    w = Z.transpose() * (form_coordinates(Y) - q0);
  }
  return out;
}

} // namespace dlm
