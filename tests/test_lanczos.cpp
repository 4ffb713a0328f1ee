// core/lanczos.hpp against operators whose spectra are known in closed form:
// the path Laplacian (Dirichlet ends) and the ring Laplacian (periodic, its
// constant null space projected out), in a scaled inner product, in both
// modes, and an early stop where the Krylov space closes.
#include "dlm/core/lanczos.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace dlm;

namespace {

const double kPi = 3.14159265358979323846;

// y = M^-1 K x for the second difference K (Dirichlet or periodic ends) and
// M = m I: symmetric in <x, y> = m sum x y, eigenvalues (2 - 2 cos t) / m.
LanczosOperator laplacian(std::size_t n, double m, bool periodic) {
  LanczosOperator op;
  op.apply = [n, m, periodic](const std::vector<double> &x, std::vector<double> &y) {
    for (std::size_t i = 0; i < n; ++i) {
      const double left = i > 0 ? x[i - 1] : periodic ? x[n - 1] : 0.0;
      const double right = i + 1 < n ? x[i + 1] : periodic ? x[0] : 0.0;
      y[i] = (2 * x[i] - left - right) / m;
    }
  };
  op.dot = [m](const std::vector<double> &x, const std::vector<double> &y) {
    double d = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      d += m * x[i] * y[i];
    return d;
  };
  return op;
}

std::vector<double> random_start(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  std::vector<double> v(n);
  for (auto &x : v)
    x = nd(gen);
  return v;
}

} // namespace

TEST_CASE("Lanczos finds the path Laplacian's exact extreme eigenvalues", "[lanczos]") {
  const std::size_t n = 40;
  const double m = 2.5;
  const double top = (2 - 2 * std::cos(n * kPi / (n + 1))) / m;
  const double bottom = (2 - 2 * std::cos(kPi / (n + 1))) / m;
  for (const bool full : {false, true}) {
    LanczosOperator op = laplacian(n, m, false);
    op.full_reorthogonalisation = full;
    const RitzValues r = lanczos(op, random_start(n, 3), int(n));
    INFO("full reorthogonalisation: " << full);
    CHECK(r.iterations == int(n));
    CHECK(r.lambda_max == Approx(top).epsilon(1e-10));
    CHECK(r.lambda_min == Approx(bottom).epsilon(1e-8));
    // Ritz values lie inside the spectrum.
    CHECK(r.lambda_max <= top * (1 + 1e-12));
  }
}

TEST_CASE("Lanczos with a projection skips the ring Laplacian's null space", "[lanczos]") {
  const std::size_t n = 64; // even: the top eigenvalue 4 / m (t = pi) is in the spectrum
  const double m = 0.5;
  LanczosOperator op = laplacian(n, m, true);
  op.full_reorthogonalisation = true;
  op.project = [](std::vector<double> &x) {
    double mean = 0;
    for (const double v : x)
      mean += v;
    mean /= double(x.size());
    for (auto &v : x)
      v -= mean;
  };
  const RitzValues r = lanczos(op, random_start(n, 11), int(n));
  // Without the projection the bottom would be 0 (the constant vector).
  CHECK(r.lambda_min == Approx((2 - 2 * std::cos(2 * kPi / n)) / m).epsilon(1e-8));
  CHECK(r.lambda_max == Approx(4 / m).epsilon(1e-10));
}

TEST_CASE("Lanczos stops where the Krylov space closes", "[lanczos]") {
  // A start made of three eigenvectors of the path Laplacian spans an
  // invariant space of dimension 3: the fourth direction vanishes.
  const std::size_t n = 30;
  std::vector<double> v(n, 0.0);
  for (const int k : {2, 9, 25})
    for (std::size_t i = 0; i < n; ++i)
      v[i] += std::sin(double(k) * double(i + 1) * kPi / double(n + 1));
  const RitzValues r = lanczos(laplacian(n, 1.0, false), v, 20);
  CHECK(r.iterations == 3);
  CHECK(r.lambda_min == Approx(2 - 2 * std::cos(2 * kPi / (n + 1))).epsilon(1e-9));
  CHECK(r.lambda_max == Approx(2 - 2 * std::cos(25 * kPi / (n + 1))).epsilon(1e-9));
}
