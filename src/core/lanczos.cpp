// Definitions of core/lanczos.hpp.
#include "dlm/core/lanczos.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace dlm {

RitzValues lanczos(const LanczosOperator &op, std::vector<double> start, int iterations) {
  if (iterations < 1)
    throw std::invalid_argument("lanczos: " + std::to_string(iterations) +
                                " iterations; allowed: >= 1");
  std::vector<double> &v = start;
  const std::size_t n = v.size();
  if (op.project)
    op.project(v);
  const double nv = std::sqrt(op.dot(v, v));
  for (auto &x : v)
    x /= nv;
  std::vector<double> v_prev(n, 0.0), w(n);
  std::vector<std::vector<double>> basis; // full reorthogonalisation only
  std::vector<double> alpha, beta;
  double b_prev = 0;
  for (int it = 0; it < iterations; ++it) {
    if (op.full_reorthogonalisation) {
      basis.push_back(v);
      op.apply(v, w);
      alpha.push_back(op.dot(v, w));
      for (int pass = 0; pass < 2; ++pass)
        for (const auto &q : basis) {
          const double c = op.dot(q, w);
          for (std::size_t e = 0; e < n; ++e)
            w[e] -= c * q[e];
        }
    } else {
      op.apply(v, w);
      for (std::size_t e = 0; e < n; ++e)
        w[e] -= b_prev * v_prev[e];
      const double a = op.dot(v, w);
      alpha.push_back(a);
      for (std::size_t e = 0; e < n; ++e)
        w[e] -= a * v[e];
    }
    if (op.project)
      op.project(w);
    const double b = std::sqrt(std::max(0.0, op.dot(w, w)));
    if (b < 1e-12 * std::abs(alpha.back()))
      break;
    beta.push_back(b);
    v_prev.swap(v);
    for (std::size_t e = 0; e < n; ++e)
      v[e] = w[e] / b;
    b_prev = b;
  }
  // The extreme eigenvalues of the tridiagonal matrix.
  const int k = int(alpha.size());
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(k, k);
  for (int i = 0; i < k; ++i) {
    T(i, i) = alpha[i];
    if (i + 1 < k)
      T(i, i + 1) = T(i + 1, i) = beta[i];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(T, Eigen::EigenvaluesOnly);
  RitzValues r;
  r.iterations = k;
  r.lambda_min = eig.eigenvalues()[0];
  r.lambda_max = eig.eigenvalues()[k - 1];
  return r;
}

} // namespace dlm
