#include "dlm/lattice/springs.hpp"

#include <cmath>
#include <stdexcept>

namespace dlm {
namespace {

Vec3 vec(const Offset &d, double a) { return a * Vec3(d[0], d[1], d[2]); }

// Canonical sign: first non-zero component positive.
Offset canonical(Offset d) {
  for (int c = 0; c < 3; ++c) {
    if (d[c] != 0) {
      if (d[c] < 0)
        d = -d;
      break;
    }
  }
  return d;
}

std::string miller(const Offset &d) {
  std::string s = "[";
  for (int c = 0; c < 3; ++c)
    s += (d[c] < 0 ? "-" : "") + std::to_string(std::abs(d[c]));
  return s + "]";
}

// The 4 hexagonal planes, by their normals (body diagonals).
const std::array<Offset, 4> kHexNormals = {{{1, 1, 1}, {-1, 1, 1}, {1, -1, 1}, {1, 1, -1}}};
// The 3 coordinate planes by their normals: xy (z), xz (y), yz (x).
const std::array<Offset, 3> kPlanarNormals = {{{0, 0, 1}, {0, 1, 0}, {1, 0, 0}}};

int dot(const Offset &a, const Offset &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct AnglePair {
  Offset j, k;
};

// Adjacent nearest-neighbour pairs (angle theta0) in the plane with normal n,
// grouped by the canonical bisector j + k (antipodal angles share it).
std::vector<std::pair<Offset, std::vector<AnglePair>>> angle_classes(const Offset &n, int cos_num,
                                                                     int cos_den) {
  // cos(theta0) = cos_num / cos_den; |j|^2 = 2 for nearest neighbours.
  std::vector<Offset> in_plane;
  for (const auto &d : nearest_offsets())
    if (dot(d, n) == 0)
      in_plane.push_back(d);
  std::vector<std::pair<Offset, std::vector<AnglePair>>> classes;
  for (size_t p = 0; p < in_plane.size(); ++p) {
    for (size_t q = p + 1; q < in_plane.size(); ++q) {
      const Offset &j = in_plane[p], &k = in_plane[q];
      // j.k / |j||k| = dot/2 must equal cos_num/cos_den
      if (dot(j, k) * cos_den != 2 * cos_num)
        continue;
      const Offset key = canonical(j + k);
      bool placed = false;
      for (auto &cl : classes)
        if (cl.first == key) {
          cl.second.push_back({j, k});
          placed = true;
        }
      if (!placed)
        classes.push_back({key, {{j, k}}});
    }
  }
  return classes;
}

} // namespace

const std::array<std::string, kCoefficientCount> &coefficient_names() {
  static const std::array<std::string, kCoefficientCount> names = [] {
    std::array<std::string, kCoefficientCount> n;
    for (int g = 0; g < kLinearGroups; ++g)
      n[g] = "k" + miller(nearest_offsets()[g]);
    int g = kFirstHexGroup;
    for (const auto &normal : kHexNormals)
      for (const auto &cl : angle_classes(normal, 1, 2))
        n[g++] = "b_h" + miller(normal) + miller(cl.first);
    n[kFirstPlanarGroup + 0] = "b_xy";
    n[kFirstPlanarGroup + 1] = "b_xz";
    n[kFirstPlanarGroup + 2] = "b_yz";
    return n;
  }();
  return names;
}

SpringKind group_kind(int group) {
  if (group < kFirstHexGroup)
    return SpringKind::Linear;
  if (group < kFirstPlanarGroup)
    return SpringKind::HexAngle;
  return SpringKind::PlanarAngle;
}

SpringSet::SpringSet(double spacing) : a_(spacing) {
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw std::invalid_argument("SpringSet: spacing must be positive and finite");

  for (int g = 0; g < kLinearGroups; ++g) {
    const Offset d = nearest_offsets()[g];
    const Vec3 n = vec(d, 1.0).normalized();
    Spring sp;
    sp.kind = SpringKind::Linear;
    sp.group = g;
    sp.sites = 2;
    sp.site = {Offset{0, 0, 0}, d, Offset{0, 0, 0}};
    sp.s = {-n, n, Vec3::Zero()};
    springs_.push_back(sp);
  }

  auto add_angles = [&](const Offset &normal, int group0, int cos_num, int cos_den, SpringKind kind,
                        bool one_group) {
    const double cos0 = double(cos_num) / cos_den;
    const auto classes = angle_classes(normal, cos_num, cos_den);
    int g = group0;
    for (const auto &cl : classes) {
      for (const auto &pair : cl.second) {
        const Vec3 rj = vec(pair.j, a_), rk = vec(pair.k, a_);
        const double lj = rj.norm(), lk = rk.norm();
        Spring sp;
        sp.kind = kind;
        sp.group = g;
        sp.sites = 3;
        sp.site = {Offset{0, 0, 0}, pair.j, pair.k};
        const Vec3 sj = rk / (lj * lk) - cos0 * rj / (lj * lj);
        const Vec3 sk = rj / (lj * lk) - cos0 * rk / (lk * lk);
        sp.s = {-(sj + sk), sj, sk};
        springs_.push_back(sp);
      }
      if (!one_group)
        ++g;
    }
  };
  int g = kFirstHexGroup;
  for (const auto &normal : kHexNormals) {
    add_angles(normal, g, 1, 2, SpringKind::HexAngle, false);
    g += 3;
  }
  for (int p = 0; p < kPlanarGroups; ++p)
    add_angles(kPlanarNormals[p], kFirstPlanarGroup + p, 0, 1, SpringKind::PlanarAngle, true);

  // Sanity of the construction itself: 6 bonds, 4 x 6 hexagonal, 3 x 4 planar.
  if (springs_.size() != 6 + 24 + 12)
    throw std::logic_error("SpringSet: wrong spring count");
}

double SpringSet::stretch(const Spring &sp, const Mat3 &grad) const {
  double delta = 0.0;
  for (int l = 0; l < sp.sites; ++l)
    delta += sp.s[l].dot(grad * vec(sp.site[l], a_));
  return delta;
}

Vec6 SpringSet::strain_gradient(const Spring &sp) const {
  Vec6 g;
  // Unit engineering strains: the shear entries carry e_ij = 1/2.
  static const int ij[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int m = 0; m < 6; ++m) {
    Mat3 e = Mat3::Zero();
    const int i = ij[m][0], j = ij[m][1];
    if (i == j)
      e(i, i) = 1.0;
    else
      e(i, j) = e(j, i) = 0.5;
    g[m] = stretch(sp, e);
  }
  return g;
}

Stencil build_stencil(const SpringSet &set, const std::array<double, kCoefficientCount> &c) {
  Stencil st;
  for (auto &b : st.neighbour)
    b.setZero();
  // Hessian of 1/2 c (sum_l s_l.u_l)^2: block (l, m) = c s_l s_m^T couples the
  // site at o_l to the site at o_m, i.e. offset o_m - o_l.
  for (const auto &sp : set.springs()) {
    for (int l = 0; l < sp.sites; ++l) {
      for (int m = 0; m < sp.sites; ++m) {
        const Mat3 block = c[sp.group] * sp.s[l] * sp.s[m].transpose();
        const Offset d = sp.site[m] - sp.site[l];
        if (d == Offset{0, 0, 0}) {
          st.self += block;
        } else {
          const int n = stencil_index(d);
          if (n < 0)
            throw std::logic_error("build_stencil: coupling outside the 18-neighbour stencil");
          st.neighbour[n] += block;
        }
      }
    }
  }
  return st;
}

} // namespace dlm
