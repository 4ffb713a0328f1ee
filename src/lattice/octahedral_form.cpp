#include "dlm/lattice/octahedral_form.hpp"

#include "dlm/lattice/lattice.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dlm {

OctahedralForm octahedral_form(const Stencil &st) {
  auto M = [&](const Offset &d) {
    const int n = stencil_index(d);
    if (n < 0)
      throw std::logic_error("octahedral_form: " + to_string(d) + " is not a stencil offset");
    return Mat3(-st.neighbour[std::size_t(n)]);
  };
  auto e = [](int a, int s) {
    Offset d{0, 0, 0};
    d[std::size_t(a)] = s;
    return d;
  };
  OctahedralForm f;
  for (int a = 0; a < 3; ++a) {
    f.G[a][a] = 4 * M(e(a, 2));
    for (int b = 0; b < 3; ++b)
      if (b != a)
        f.G[a][a] += M(e(a, 1) + e(b, 1)) + M(e(a, 1) - e(b, 1));
  }
  for (int p = 0; p < 3; ++p) {
    const int a = kPairA[p], b = kPairB[p];
    const Mat3 plus = M(e(a, 1) + e(b, 1)), minus = M(e(a, 1) - e(b, 1));
    f.G[a][b] = plus - minus;
    f.G[b][a] = (plus - minus).transpose();
    f.B[p] = 0.5 * (plus + minus);
  }
  return f;
}

namespace {
// The symbol and its parts per axis (MatchedLayerStability).
Mat3 symbol(const OctahedralForm &f, const Vec3 &k, Mat3 *part) {
  double s[3], c[3], r[3];
  for (int a = 0; a < 3; ++a) {
    s[a] = std::sin(k[a]);
    c[a] = std::cos(k[a]);
  }
  const double est = 0.5 * (c[0] + c[1] + c[2]) - 0.5 * c[0] * c[1] * c[2]; // u_est's symbol
  for (int a = 0; a < 3; ++a)
    r[a] = c[a] - est;
  Mat3 K = Mat3::Zero();
  if (part)
    for (int a = 0; a < 3; ++a)
      part[a] = Mat3::Zero();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      K += s[a] * s[b] * f.G[a][b];
      if (part)
        part[a] += s[a] * s[b] * (f.G[a][b] + f.G[b][a]);
    }
  for (int q = 0; q < 3; ++q) {
    const int a = kPairA[q], b = kPairB[q];
    K += 2 * (r[a] - r[b]) * (r[a] - r[b]) * f.B[q];
    if (part) {
      part[a] += 8 * r[a] * (r[a] - r[b]) * f.B[q];
      part[b] += 8 * r[b] * (r[b] - r[a]) * f.B[q];
    }
  }
  return K;
}
} // namespace

Mat3 octahedral_symbol(const OctahedralForm &f, const Vec3 &k) { return symbol(f, k, nullptr); }

double MatchedLayerStability::ratio() const { return std::max({need[0], need[1], need[2]}); }
double MatchedLayerStability::bound() const { return std::min({most[0], most[1], most[2]}); }
double MatchedLayerStability::layer_ratio() const {
  const double need = ratio();
  if (need <= kSeparableNeed)
    return 0.0;
  const double r = kMultiaxialMargin * need;
  return r <= kMultiaxialMax && r <= bound() ? r : -1.0;
}

LayerModeTerms matched_layer_terms(const OctahedralForm &f, const Vec3 &k) {
  Mat3 part[3];
  const Eigen::SelfAdjointEigenSolver<Mat3> es(symbol(f, k, part));
  LayerModeTerms t;
  t.lambda = es.eigenvalues();
  for (int mode = 0; mode < 3; ++mode) {
    const Vec3 u = es.eigenvectors().col(mode);
    for (int a = 0; a < 3; ++a)
      t.e(mode, a) = u.dot(part[a] * u) / (2 * t.lambda[mode]);
  }
  return t;
}

MatchedLayerStability matched_layer_stability(const OctahedralForm &f, int grid) {
  MatchedLayerStability out;
  out.most.fill(std::numeric_limits<double>::infinity());
  double worst = 0;
  for (int ix = 0; ix < grid; ++ix)
    for (int iy = 0; iy < grid; ++iy)
      for (int iz = 0; iz < grid; ++iz) {
        // Off the grid's symmetric points by a little, so that no mode is
        // degenerate there by symmetry alone.
        const Vec3 k(M_PI * (2.0 * ix / grid - 1) + 1e-3, M_PI * (2.0 * iy / grid - 1) + 2e-3,
                     M_PI * (2.0 * iz / grid - 1) + 3e-3);
        const LayerModeTerms t = matched_layer_terms(f, k);
        for (int mode = 0; mode < 3; ++mode) {
          if (!(t.lambda[mode] > 1e-9 * t.lambda[2]))
            continue;
          for (int a = 0; a < 3; ++a) {
            const double e = t.e(mode, a);
            auto &w = out.worst[std::size_t(a)];
            w = std::min(w, e);
            if (e < worst) {
              worst = e;
              out.worst_k = {k[0], k[1], k[2]};
            }
            const double rest = t.e(mode, (a + 1) % 3) + t.e(mode, (a + 2) % 3);
            if (e < 0) {
              auto &need = out.need[std::size_t(a)];
              need = rest > 0 ? std::max(need, -e / rest) : std::numeric_limits<double>::infinity();
            } else if (rest < 0) {
              auto &most = out.most[std::size_t(a)];
              most = std::min(most, e / -rest);
            }
          }
        }
      }
  return out;
}

const std::array<Offset, 14> &octahedral_neighbours() {
  static const std::array<Offset, 14> n = [] {
    std::array<Offset, 14> o{};
    o[0] = {-1, 0, 0};
    o[1] = {1, 0, 0};
    o[2] = {0, -1, 0};
    o[3] = {0, 1, 0};
    o[4] = {0, 0, -1};
    o[5] = {0, 0, 1};
    int c = 6;
    for (int sz = -1; sz <= 1; sz += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sx = -1; sx <= 1; sx += 2)
          o[std::size_t(c++)] = {sx, sy, sz};
    return o;
  }();
  return n;
}

} // namespace dlm
