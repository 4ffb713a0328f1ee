// Geometry of the spring set: counts, invariances, and the stencil against
// the spring energy it came from.
#include "host_lattice.hpp"

#include "dlm/lattice/springs.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <set>

using namespace dlm;

namespace {

std::array<double, kCoefficientCount> random_coefficients(unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(0.5, 2.0);
  std::array<double, kCoefficientCount> c;
  for (auto &x : c)
    x = d(gen);
  return c;
}

} // namespace

TEST_CASE("the lattice unit has the paper's springs", "[lattice]") {
  const SpringSet set(5.0);
  int linear = 0, hex = 0, planar = 0;
  std::array<int, kCoefficientCount> per_group{};
  for (const auto &sp : set.springs()) {
    per_group[sp.group]++;
    linear += sp.kind == SpringKind::Linear;
    hex += sp.kind == SpringKind::HexAngle;
    planar += sp.kind == SpringKind::PlanarAngle;
    REQUIRE(group_kind(sp.group) == sp.kind);
  }
  CHECK(linear == 6);
  CHECK(hex == 24);
  CHECK(planar == 12);
  for (int g = 0; g < kCoefficientCount; ++g)
    CHECK(per_group[g] == (g < kFirstHexGroup ? 1 : g < kFirstPlanarGroup ? 2 : 4));
  // Distinct names.
  std::set<std::string> names(coefficient_names().begin(), coefficient_names().end());
  CHECK(names.size() == kCoefficientCount);
  // The 12 nearest neighbours are antipodal in pairs n, n+6 and at a*sqrt(2).
  for (int n = 0; n < 6; ++n)
    CHECK(nearest_offsets()[n] == -nearest_offsets()[n + 6]);
  // Every spring joins sites of equal parity: one FCC lattice.
  for (const auto &sp : set.springs())
    for (int l = 0; l < sp.sites; ++l)
      CHECK((sp.site[l][0] + sp.site[l][1] + sp.site[l][2]) % 2 == 0);
}

TEST_CASE("angles have their equilibrium values and groups are antipodal", "[lattice]") {
  const SpringSet set(1.0);
  for (const auto &sp : set.springs()) {
    if (sp.kind == SpringKind::Linear)
      continue;
    const Vec3 j(sp.site[1][0], sp.site[1][1], sp.site[1][2]);
    const Vec3 k(sp.site[2][0], sp.site[2][1], sp.site[2][2]);
    const double cos0 = j.dot(k) / (j.norm() * k.norm());
    CHECK(cos0 == Approx(sp.kind == SpringKind::HexAngle ? 0.5 : 0.0).margin(1e-15));
    // The antipodal angle (-j, -k) exists in the same group.
    bool found = false;
    for (const auto &other : set.springs())
      if (other.sites == 3 && other.group == sp.group &&
          ((other.site[1] == -sp.site[1] && other.site[2] == -sp.site[2]) ||
           (other.site[1] == -sp.site[2] && other.site[2] == -sp.site[1])))
        found = true;
    CHECK(found);
  }
}

TEST_CASE("spring stretches are translation and rotation invariant", "[lattice]") {
  const SpringSet set(5.0);
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  const auto c = random_coefficients(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec3 t(nd(gen), nd(gen), nd(gen));
    const Vec3 w = 1e-3 * Vec3(nd(gen), nd(gen), nd(gen));
    Mat3 W; // infinitesimal rotation u = w x x
    W << 0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0;
    Mat3 E; // a comparable symmetric strain
    E << nd(gen), nd(gen), nd(gen), 0, nd(gen), nd(gen), 0, 0, nd(gen);
    E = 0.5 * (E + E.transpose().eval());
    E *= w.norm() / E.norm();
    double f_rot = 0.0, f_strain = 0.0, f_trans = 0.0, scale = 0.0;
    for (const auto &sp : set.springs()) {
      Vec3 ssum = Vec3::Zero();
      double delta_t = 0.0;
      for (int l = 0; l < sp.sites; ++l) {
        ssum += sp.s[l];
        delta_t += sp.s[l].dot(t);
      }
      CHECK(ssum.norm() < 1e-15 * sp.s[1].norm() * 10);
      const double d_rot = set.stretch(sp, W), d_strain = set.stretch(sp, E);
      for (int l = 0; l < sp.sites; ++l) {
        f_rot = std::max(f_rot, std::abs(c[sp.group] * d_rot) * sp.s[l].norm());
        f_strain = std::max(f_strain, std::abs(c[sp.group] * d_strain) * sp.s[l].norm());
      }
      f_trans = std::max(f_trans, std::abs(c[sp.group] * delta_t) * sp.s[1].norm());
      // force of moving one site alone by t: the comparable non-rigid motion
      scale = std::max(scale, c[sp.group] * sp.s[1].squaredNorm() * t.norm());
    }
    REQUIRE(f_strain > 0);
    CHECK(f_rot < 1e-12 * f_strain);
    CHECK(f_trans < 1e-12 * scale);
  }
}

TEST_CASE("stencil forces are minus the gradient of the spring energy", "[lattice]") {
  const double a = 5.0;
  const SpringSet set(a);
  const auto c = random_coefficients(11);
  const Stencil st = build_stencil(set, c);
  // Translation invariance of the operator: K_0 = -sum_d K_d; symmetry K_-d = K_d^T.
  Mat3 sum = st.self;
  for (int n = 0; n < kStencilCount; ++n) {
    sum += st.neighbour[n];
    const int m = stencil_index(-stencil_offsets()[n]);
    REQUIRE(m >= 0);
    CHECK((st.neighbour[n] - st.neighbour[m].transpose()).norm() <= 1e-15 * st.self.norm() * 10);
  }
  CHECK(sum.norm() < 1e-14 * st.self.norm());

  const test::HostLattice lat(6);
  std::mt19937 gen(5);
  std::normal_distribution<double> nd;
  std::vector<double> u(3 * lat.size());
  for (auto &x : u)
    x = nd(gen);
  // Stencil force f_i = -sum_d K_d u_(i+d) - K_0 u_i.
  std::vector<double> f(3 * lat.size(), 0.0);
  for (int i = 0; i < lat.size(); ++i) {
    Vec3 fi = -st.self * Vec3(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    for (int n = 0; n < kStencilCount; ++n) {
      const int j = lat.site(lat.sites[i] + stencil_offsets()[n]);
      fi -= st.neighbour[n] * Vec3(u[3 * j], u[3 * j + 1], u[3 * j + 2]);
    }
    for (int d = 0; d < 3; ++d)
      f[3 * i + d] = fi[d];
  }
  // Central finite differences of the spring-by-spring energy. The energy is
  // quadratic, so the central difference is exact up to rounding.
  double max_err = 0.0, max_f = 0.0;
  const double h = 1e-3;
  for (int dof = 0; dof < 3 * lat.size(); dof += 7) {
    auto up = u, um = u;
    up[dof] += h;
    um[dof] -= h;
    const double grad = (lat.energy(set, c, up) - lat.energy(set, c, um)) / (2 * h);
    max_err = std::max(max_err, std::abs(f[dof] + grad));
    max_f = std::max(max_f, std::abs(f[dof]));
  }
  CHECK(max_err < 1e-7 * max_f);
}
