// The lattice operator written at its octahedral holes
// (lattice/octahedral_form.hpp) against the stencil's 18 blocks, and the
// octahedral PML's passes (engine/octahedral_pml.hpp) with their stretch
// switched off against the interior kernel's force, on every backend.
#include "dlm/engine/octahedral_pml.hpp"
#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "execspaces.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace dlm;

namespace {

std::vector<Medium> octahedral_media() {
  return {isotropic(3000, 1730, 2000), igel1995(3000, 2000, VoigtOrder::Standard),
          igel1995(3000, 2000, VoigtOrder::Paper),
          vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 60, 20)};
}

// A periodic cubic grid of n^3 points holding a 3-vector per point.
struct Grid {
  int n;
  std::vector<Vec3> v;
  explicit Grid(int n_) : n(n_), v(std::size_t(n_) * n_ * n_, Vec3::Zero()) {}
  Vec3 &at(int i, int j, int k) {
    auto w = [&](int x) { return ((x % n) + n) % n; };
    return v[std::size_t((w(i) * n + w(j)) * n + w(k))];
  }
};

} // namespace

// The regrouping is exact: at every site of a periodic box, random
// displacements give the stencil's force to rounding, for an isotropic, a
// triclinic (Igel, both Voigt orders) and a tilted VTI medium.
TEST_CASE("the lattice operator at its octahedral holes is the stencil's", "[lattice][pml]") {
  const double a = 5.0;
  const int n = 8;
  const StiffnessInversion inv(a);
  const SpringSet set(a);
  for (const Medium &med : octahedral_media()) {
    const Stencil st = build_stencil(set, inv.solve(med));
    const OctahedralForm form = octahedral_form(st);
    std::mt19937 gen(7);
    std::normal_distribution<double> nd;
    Grid u(n), w0(n), w1(n), w2(n), z0(n), z1(n), z2(n);
    Grid *w[3] = {&w0, &w1, &w2}, *z[3] = {&z0, &z1, &z2};
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          if ((i + j + k) % 2 == 0)
            u.at(i, j, k) = Vec3(nd(gen), nd(gen), nd(gen));
    const auto &nb = octahedral_neighbours();
    // At the holes: W_a = sum_b G_ab D_b u, Z_a = sum_b +-B_ab (rho_a - rho_b).
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          if ((i + j + k) % 2 == 0)
            continue;
          Vec3 s[14];
          for (int t = 0; t < 14; ++t)
            s[t] = u.at(i + nb[t][0], j + nb[t][1], k + nb[t][2]);
          Vec3 face = Vec3::Zero(), corner = Vec3::Zero();
          for (int t = 0; t < 6; ++t)
            face += s[t];
          for (int t = 6; t < 14; ++t)
            corner += s[t];
          Vec3 D[3], rho[3];
          for (int c = 0; c < 3; ++c) {
            D[c] = 0.5 * (s[2 * c + 1] - s[2 * c]);
            rho[c] = 0.5 * (s[2 * c + 1] + s[2 * c]) - (face / 4 - corner / 16);
          }
          for (int c = 0; c < 3; ++c) {
            Vec3 x = Vec3::Zero();
            for (int b = 0; b < 3; ++b)
              x += form.G[c][b] * D[b];
            w[c]->at(i, j, k) = x;
          }
          const Vec3 vxy = form.B[0] * (rho[0] - rho[1]), vxz = form.B[1] * (rho[0] - rho[2]),
                     vyz = form.B[2] * (rho[1] - rho[2]);
          z0.at(i, j, k) = vxy + vxz;
          z1.at(i, j, k) = vyz - vxy;
          z2.at(i, j, k) = -vxz - vyz;
        }
    double err = 0, fmax = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          if ((i + j + k) % 2 != 0)
            continue;
          Vec3 f = Vec3::Zero();
          for (int q = 0; q < kStencilCount; ++q) {
            const Offset &d = stencil_offsets()[std::size_t(q)];
            f -=
                st.neighbour[std::size_t(q)] * (u.at(i + d[0], j + d[1], k + d[2]) - u.at(i, j, k));
          }
          Vec3 g = Vec3::Zero();
          for (int c = 0; c < 3; ++c) {
            Offset e{0, 0, 0};
            e[std::size_t(c)] = 1;
            g -= 0.5 *
                 (w[c]->at(i - e[0], j - e[1], k - e[2]) - w[c]->at(i + e[0], j + e[1], k + e[2]));
            Vec3 faces = Vec3::Zero(), corners = Vec3::Zero();
            for (int t = 0; t < 6; ++t)
              faces += z[c]->at(i + nb[t][0], j + nb[t][1], k + nb[t][2]);
            for (int t = 6; t < 14; ++t)
              corners += z[c]->at(i + nb[t][0], j + nb[t][1], k + nb[t][2]);
            g -= 2 * (0.5 * (z[c]->at(i - e[0], j - e[1], k - e[2]) +
                             z[c]->at(i + e[0], j + e[1], k + e[2])) -
                      faces / 4 + corners / 16);
          }
          err = std::max(err, (g - f).cwiseAbs().maxCoeff());
          fmax = std::max(fmax, f.cwiseAbs().maxCoeff());
        }
    INFO(med.label << ": largest difference " << err << " of the largest force " << fmax);
    CHECK(fmax > 0);
    CHECK(err < 1e-12 * fmax);
  }
}

// The passes with every stretch switched off (c = 0, memory kept) add the
// regrouped force minus the stencil's: nothing, to rounding, at every site
// of the layers of a rigid box with layers on four faces and a periodic
// axis. With the stretch on, the first step's correction is not nothing.
TEMPLATE_LIST_TEST_CASE("the octahedral PML's passes without stretch are the lattice",
                        "[engine][pml]", dlm::test::ExecSpaces) {
  using Space = TestType;
  using Mem = typename Space::memory_space;
  using Field = Kokkos::View<double *, Kokkos::LayoutRight, Mem>;
  const double a = 5.0;
  const Medium med = igel1995(3000, 2000, VoigtOrder::Paper);
  const SiteMedium sites = uniform_site_medium(med, a, {20, 8, 16});
  PmlProfile prof;
  prof.thickness = {4, 5, 0, 0, 3, 4};
  prof.periodic = {false, true, false};
  prof.d0 = PmlProfile::damping_for(1e-3, 3000, 4, a);
  prof.alpha_max = M_PI * 20;
  prof.alpha_floor = 0.1;
  prof.anisotropic = true; // Igel's medium: the passes, not the layer's stability
  const double dt = 2e-4;
  const FccLayout &L = sites.layout;
  for (bool stretched : {false, true}) {
    OctahedralPmlTables<double> t = build_octahedral_pml<double>(sites, dt, prof);
    REQUIRE(t.hole_blocks > 0);
    REQUIRE(t.site_blocks > 0);
    if (!stretched) {
      std::fill(t.hole_c.begin(), t.hole_c.end(), 0.0);
      std::fill(t.site_c.begin(), t.site_c.end(), 0.0);
    }
    OctahedralPml<double, Space> pml(t);
    Field u[3], next[3];
    std::mt19937 gen(11);
    std::normal_distribution<double> nd;
    for (int c = 0; c < 3; ++c) {
      u[c] = Field("u", L.padded_size());
      next[c] = Field("next", L.padded_size());
      auto h = Kokkos::create_mirror_view(u[c]);
      for (int i = 0; i < L.nx; ++i)
        for (int j = -2; j < L.ny + 2; ++j) // the periodic y halo: its copy
          for (int m = 1; m <= L.nz / 2; ++m) {
            const int jj = (j + L.ny) % L.ny;
            std::mt19937 g2(unsigned((i * 97 + jj) * 131 + m + 1000 * c));
            h(L.index(i, j, m)) = std::normal_distribution<double>()(g2);
          }
      Kokkos::deep_copy(u[c], h);
    }
    (void)nd;
    pml.apply(u, next);
    double largest = 0;
    for (int c = 0; c < 3; ++c) {
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), next[c]);
      for (std::size_t s = 0; s < h.extent(0); ++s)
        largest = std::max(largest, std::abs(h(s)));
    }
    // The force's scale: dt^2 |K/m| |u| ~ dt^2 (v/a)^2 ~ 1e-2 here.
    const double scale = dt * dt * std::pow(3000.0 / a, 2);
    INFO((stretched ? "stretched" : "no stretch")
         << ": largest correction " << largest << " against dt^2 (v/a)^2 = " << scale);
    if (stretched)
      CHECK(largest > 1e-3 * scale);
    else
      CHECK(largest < 1e-12 * scale);
  }
}
