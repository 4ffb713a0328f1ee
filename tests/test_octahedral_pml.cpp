// The lattice operator written at its octahedral holes
// (lattice/octahedral_form.hpp) against the stencil's 18 blocks, and the
// octahedral PML's passes (engine/octahedral_pml.hpp) with their stretch
// switched off against the interior kernel's force, on every backend.
#include "dlm/engine/octahedral_pml.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/scene/scene.hpp"
#include "dlm/verify/group_velocity.hpp"
#include "dlm/verify/initial_field.hpp"
#include "execspaces.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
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

// The growth terms of a matched layer (lattice/octahedral_form.hpp,
// matched_layer_stability) from the form's symbol: the symbol is the
// stencil's dynamical matrix, and at long wavelengths each mode's E_a / 2
// lambda is n_a V_a / v of the continuum's plane wave (Christoffel group
// velocity; Becache, Fauqueux & Joly 2003), whose sign decides whether a
// layer on axis a grows. Igel's medium violates it in the continuum: the
// least multi-axial ratio the lattice finds holds at least the continuum's.
TEST_CASE("the matched layer's growth terms are the lattice's symbol and, for long waves, "
          "n_a V_a / v",
          "[lattice][pml]") {
  const double a = 5.0;
  const StiffnessInversion inv(a);
  const SpringSet set(a);
  std::mt19937 gen(11);
  std::normal_distribution<double> nd;
  for (const Medium &med : octahedral_media()) {
    const Stencil st = build_stencil(set, inv.solve(med));
    const OctahedralForm form = octahedral_form(st);
    double err = 0;
    for (int r = 0; r < 20; ++r) {
      const Vec3 k(3 * nd(gen), 3 * nd(gen), 3 * nd(gen));
      const Eigen::Matrix3cd D = dynamical_matrix(st, a, k / a);
      err = std::max(err, (D.real() - octahedral_symbol(form, k)).norm() / D.norm() +
                              D.imag().norm() / D.norm());
    }
    INFO(med.label << ": symbol against the dynamical matrix " << err);
    CHECK(err < 1e-12);
    double worst = 0, need_continuum[3] = {0, 0, 0};
    int compared = 0;
    for (int r = 0; r < 400; ++r) {
      const Vec3 n = Vec3(nd(gen), nd(gen), nd(gen)).normalized();
      const LayerModeTerms t = matched_layer_terms(form, 0.01 * n);
      for (int sheet = 0; sheet < 3; ++sheet) {
        const PlaneWave pw = plane_wave(med, n, sheet);
        for (int ax = 0; ax < 3; ++ax) {
          const double want = n[ax] * pw.vg[ax] / pw.v;
          if (want < 0)
            need_continuum[ax] = std::max(need_continuum[ax], -want / (1 - want));
          if (pw.gap < 0.05)
            continue; // near a degenerate direction the modes mix
          worst = std::max(worst, std::abs(t.e(sheet, ax) - want));
          ++compared;
        }
      }
    }
    const MatchedLayerStability s = matched_layer_stability(form);
    INFO(med.label << ": " << compared << " terms at k = 0.01 against n_a V_a / v, worst " << worst
                   << "; least ratio (lattice) " << s.need[0] << ", " << s.need[1] << ", "
                   << s.need[2] << ", continuum " << need_continuum[0] << ", " << need_continuum[1]
                   << ", " << need_continuum[2]);
    CHECK(compared > 1000);
    CHECK(worst < 2e-3);
    for (int ax = 0; ax < 3; ++ax)
      CHECK(s.need[std::size_t(ax)] >= 0.8 * need_continuum[ax]);
    if (is_isotropic(med.C, 1e-9))
      for (int ax = 0; ax < 3; ++ax)
        CHECK(need_continuum[ax] == 0);
  }
}

// The passes against a direct evaluation of the stretched operator: from
// zero memory, the first step's stretch is 1 + c per difference (c of the
// point's axis: psi = c D), so f~ = -sum_a (1 + c_a(x)) D_a^T W~_a
// - 2 sum_a (1 + c_a(x))^2 rho_a^T Z~_a with W~_a = sum_b G_ab (1 + c_b(q)) D_b u
// and Z~ from rho~_a = (1 + c_a(q))^2 rho_a, hole by hole and site by site
// on the host, without the boxes or the passes' algebra of changes. A rigid
// box with layers on four faces (edges too) and a periodic axis, and one with
// layers on all six (every kind of box: rows along z and lines along y), both
// kernel families; with the stretch off (c = 0) the passes add exactly nothing.
TEMPLATE_LIST_TEST_CASE("the octahedral PML's passes against the stretched operator",
                        "[engine][pml]", dlm::test::ExecSpaces) {
  using Space = TestType;
  using Mem = typename Space::memory_space;
  using Field = Kokkos::View<double *, Kokkos::LayoutRight, Mem>;
  const double a = 5.0;
  // Igel's medium: every coefficient; isotropic: the orthotropic ones only.
  const bool iso = GENERATE(false, true);
  const Medium med = iso ? isotropic(3000, 1730, 2000) : igel1995(3000, 2000, VoigtOrder::Paper);
  const bool all_faces = GENERATE(false, true);
  // Multi-axial layers (M-PML): every box damps every axis, its stretch
  // following the depths along the box's own layer axes.
  const double multiaxial = GENERATE(0.0, 0.3);
  const SiteMedium sites = uniform_site_medium(med, a, {20, all_faces ? 14 : 8, 16});
  PmlProfile prof;
  prof.thickness = {4, 5, all_faces ? 3 : 0, all_faces ? 4 : 0, 3, 4};
  prof.periodic = {false, !all_faces, false};
  const bool py = prof.periodic[1];
  prof.d0 = PmlProfile::damping_for(1e-3, 3000, 4, a);
  prof.alpha_max = M_PI * 20;
  prof.alpha_floor = 0.1;
  prof.anisotropic = true; // Igel's medium: the passes, not the layer's stability
  prof.multiaxial = multiaxial;
  const double dt = 2e-4;
  const FccLayout &L = sites.layout;
  const int n[3] = {L.nx, L.ny, L.nz};
  // Random displacements; a periodic y halo holds its copy.
  auto value = [&](int c, int i, int j, int k) {
    std::mt19937 g2(unsigned(((i * 97 + (j + n[1]) % n[1]) * 131 + k) * 3 + c + 7));
    return std::normal_distribution<double>()(g2);
  };
  auto U = [&](int i, int j, int k) {
    if (i < 0 || i >= n[0] || k < 0 || k >= n[2] || (!py && (j < 0 || j >= n[1])))
      return Vec3(Vec3::Zero()); // the rigid halo
    return Vec3(value(0, i, j, k), value(1, i, j, k), value(2, i, j, k));
  };
  const StiffnessInversion inv(a);
  const OctahedralForm form = octahedral_form(build_stencil(SpringSet(a), inv.solve(med)));
  const double mass = sites.table_mass[0];
  // The host family with a thread per box, and with the space's threads
  // sharing each box (its team barriers between planes); the portable family.
  const int threads = Space().concurrency();
  for (int run = 0; run < 6; ++run) {
    const bool stretched = run >= 3;
    const KernelFamily family = run % 3 == 1 ? KernelFamily::Portable : KernelFamily::Host;
    const int per_box = run % 3 == 2 ? threads : 0;
    if (per_box == 1)
      continue; // the same as run % 3 == 0
    OctahedralPmlTables<double> t = build_octahedral_pml<double>(sites, dt, prof);
    // x-, x+ faces; z-, z+ faces; 4 xz edges (y periodic), or all 26 boxes
    REQUIRE(t.boxes.size() == (all_faces ? 26u : 8u));
    REQUIRE(t.ortho == iso);
    REQUIRE(t.hole_mem > 0);
    REQUIRE(t.site_mem > 0);
    for (const OctahedralBox &b : t.boxes) {
      REQUIRE(b.mask == (multiaxial > 0 ? 7 : b.own));
      REQUIRE(b.multi == (multiaxial > 0 ? 16 : 0));
    }
    if (!stretched)
      for (std::size_t e = 1; e < t.bc.size(); e += 2)
        t.bc[e] = 0; // c = 0: the memory stays 0
    // c of axis ax at a point, from the profile (not the tables).
    auto c_of = [&](int ax, const int co[3]) {
      if (!stretched)
        return 0.0;
      double depth[3];
      for (int b = 0; b < 3; ++b)
        depth[b] = prof.periodic[std::size_t(b)] ? 0.0 : layer_depth(prof, b, n[b], co[b]);
      return double(multiaxial_stretch(prof, depth, ax, prof.multiaxial, dt).c);
    };
    OctahedralPml<double, Space> pml(t, family, per_box);
    Field u[3], next[3];
    for (int c = 0; c < 3; ++c) {
      u[c] = Field("u", L.padded_size());
      next[c] = Field("next", L.padded_size());
      auto h = Kokkos::create_mirror_view(u[c]);
      for (int i = 0; i < L.nx; ++i)
        for (int j = py ? -2 : 0; j < L.ny + (py ? 2 : 0); ++j)
          for (int m = 1; m <= L.nz / 2; ++m)
            h(L.index(i, j, m)) = value(c, i, j, FccLayout::k_of(i, j, m));
      Kokkos::deep_copy(u[c], h);
    }
    pml.apply(u, next);
    // The holes' W and Z, plain and stretched, keyed by (i, j mod ny, k).
    struct Hole {
      Vec3 W[3], Z[3], Ws[3], Zs[3];
    };
    std::map<std::array<int, 3>, Hole> holes;
    const auto &nb = octahedral_neighbours();
    for (int i = -1; i <= n[0]; ++i)
      for (int j = py ? 0 : -1; j < n[1] + (py ? 0 : 1); ++j)
        for (int k = -1; k <= n[2]; ++k) {
          if (((i + j + k) & 1) == 0)
            continue;
          Vec3 sv[14], face = Vec3::Zero(), corner = Vec3::Zero();
          for (int q = 0; q < 14; ++q)
            sv[q] = U(i + nb[q][0], j + nb[q][1], k + nb[q][2]);
          for (int q = 0; q < 6; ++q)
            face += sv[q];
          for (int q = 6; q < 14; ++q)
            corner += sv[q];
          const int co[3] = {i, j, k};
          Vec3 g[3], rho[3], gs[3], rhos[3];
          for (int ax = 0; ax < 3; ++ax) {
            g[ax] = 0.5 * (sv[2 * ax + 1] - sv[2 * ax]);
            rho[ax] = 0.5 * (sv[2 * ax + 1] + sv[2 * ax]) - (face / 4 - corner / 16);
            const double f = 1 + c_of(ax, co);
            gs[ax] = f * g[ax];
            rhos[ax] = f * f * rho[ax];
          }
          Hole hl;
          for (int ax = 0; ax < 3; ++ax) {
            hl.W[ax] = hl.Ws[ax] = Vec3::Zero();
            for (int b = 0; b < 3; ++b) {
              hl.W[ax] += form.G[ax][b] * g[b] / mass;
              hl.Ws[ax] += form.G[ax][b] * gs[b] / mass;
            }
          }
          auto zs = [&](const Vec3 *r, Vec3 *Z) {
            const Vec3 vxy = form.B[0] * (r[0] - r[1]) / mass,
                       vxz = form.B[1] * (r[0] - r[2]) / mass,
                       vyz = form.B[2] * (r[1] - r[2]) / mass;
            Z[0] = vxy + vxz;
            Z[1] = vyz - vxy;
            Z[2] = -vxz - vyz;
          };
          zs(rho, hl.Z);
          zs(rhos, hl.Zs);
          holes[{i, j, k}] = hl;
        }
    std::vector<Kokkos::View<double *, Kokkos::HostSpace>> out;
    for (int c = 0; c < 3; ++c)
      out.push_back(Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), next[c]));
    double err = 0, largest = 0;
    for (int i = 0; i < n[0]; ++i)
      for (int j = 0; j < n[1]; ++j)
        for (int m = 1; m <= n[2] / 2; ++m) {
          const int k = FccLayout::k_of(i, j, m), co[3] = {i, j, k};
          auto hole = [&](int q) -> const Hole & {
            const int jq = py ? (j + nb[q][1] + n[1]) % n[1] : j + nb[q][1];
            return holes.at({i + nb[q][0], jq, k + nb[q][2]});
          };
          Vec3 fs = Vec3::Zero(), f = Vec3::Zero();
          for (int ax = 0; ax < 3; ++ax) {
            const double c1 = 1 + c_of(ax, co);
            Vec3 h = 0.5 * (hole(2 * ax).W[ax] - hole(2 * ax + 1).W[ax]),
                 hs = 0.5 * (hole(2 * ax).Ws[ax] - hole(2 * ax + 1).Ws[ax]);
            Vec3 tz = 0.5 * (hole(2 * ax).Z[ax] + hole(2 * ax + 1).Z[ax]),
                 ts = 0.5 * (hole(2 * ax).Zs[ax] + hole(2 * ax + 1).Zs[ax]);
            for (int q = 0; q < 14; ++q) {
              const double w = q < 6 ? -0.25 : 0.0625;
              tz += w * hole(q).Z[ax];
              ts += w * hole(q).Zs[ax];
            }
            f -= h + 2 * tz;
            fs -= c1 * hs + 2 * c1 * c1 * ts;
          }
          const Vec3 want = dt * dt * (fs - f);
          const int sl = L.index(i, j, m);
          const Vec3 got(out[0](sl), out[1](sl), out[2](sl));
          err = std::max(err, (got - want).cwiseAbs().maxCoeff());
          largest = std::max(largest, want.cwiseAbs().maxCoeff());
          if (!stretched)
            largest = std::max(largest, got.cwiseAbs().maxCoeff());
        }
    const double scale = dt * dt * std::pow(3000.0 / a, 2); // dt^2 |K/m| |u|
    INFO((iso ? "isotropic, " : "Igel, ")
         << (all_faces ? "every face, " : "x and z faces, ") << "multi-axial " << multiaxial << ", "
         << (stretched ? "stretched" : "no stretch") << ", " << to_string(family)
         << " family, threads per box " << per_box << ": largest correction " << largest
         << ", largest difference from the direct evaluation " << err << ", dt^2 (v/a)^2 "
         << scale);
    if (stretched) {
      CHECK(largest > 1e-3 * scale);
      CHECK(err < 1e-12 * largest);
    } else {
      CHECK(largest == 0);
    }
  }
}

// dlm run's memory check counts the octahedral layers' memory (not the
// positive form's 1.1 KB per position): at least what the tables allocate,
// at most 3x it. The PML's share is the estimate less that of the same
// scene with a sponge over the same sites.
TEST_CASE("the memory estimate holds the octahedral PML's memory", "[run][pml]") {
  const std::string text =
      "[grid]\nspacing = 5.0\npoints = [60, 50, 40]\n[time]\nduration = "
      "0.1\n[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1730.0\n"
      "rho = 2000.0\n[[source]]\nposition = [150.0, 125.0, 100.0]\nf0 = 20.0\n";
  const Scene pml = parse_scene(text, "pml");
  REQUIRE(pml.absorbing.sized);
  REQUIRE(pml.absorbing.thickness == 12);
  const Scene sponge =
      parse_scene(text + "[boundary]\nthickness = 12\n", "sponge"); // the same sites, no PML
  const double share = estimated_bytes(pml) - estimated_bytes(sponge);
  const Medium med = isotropic(3000, 1730, 2000);
  PmlProfile prof;
  prof.thickness = {12, 12, 12, 12, 12, 12};
  prof.d0 = PmlProfile::damping_for(1e-3, 3000, 12, 5.0);
  prof.alpha_max = M_PI * 20;
  const auto t =
      build_octahedral_pml<float>(uniform_site_medium(med, 5.0, {60, 50, 40}), 5e-4, prof);
  // The memory and the holes' values: in memory (the portable family) or in
  // rings of planes beside the slabs of u (the host family).
  const double actual =
      double(t.hole_mem + t.site_mem + std::max(t.wz, t.ring + t.slab)) * sizeof(float);
  INFO("estimated " << share << " bytes, the tables allocate " << actual);
  CHECK(share >= actual);
  CHECK(share <= 3 * actual);
}

// What matched_layer_stability predicts, in the engine: over Igel's medium
// (paper order: the lattice's least multi-axial ratio 0.34) the separable
// octahedral layer grows, and at the ratio the engine takes from the medium
// (kMultiaxialFromMedium: 1.2x the need) it falls and stays down. 20^3
// points, 5-site layers on every face (edges, corners), 4000 steps at
// 0.9 dt_max, float, from a smooth bump at rest (measured: the separable
// layer's interior energy 23 by step 500 and 4e61 by 3500; the multi-axial
// one's 2e-4 by step 500 and 5e-13 at 4000).
TEST_CASE("the octahedral PML grows over Igel's medium unaided and falls at the lattice's "
          "multi-axial ratio",
          "[engine][pml]") {
  const double a = 5.0;
  const int n = 20, T = 5, steps = 4000;
  const Medium med = igel1995(3000, 2000, VoigtOrder::Paper);
  const StiffnessInversion inv(a);
  const Certificate cert = certify(med, inv, inv.solve(med));
  const SiteMedium sites = uniform_site_medium(med, a, {n, n, n});
  const double need =
      matched_layer_stability(octahedral_form(build_stencil(SpringSet(a), inv.solve(med)))).ratio();
  for (const bool multi : {false, true}) {
    EngineOptions opt;
    opt.dt = 0.9 * cert.dt_max;
    opt.absorber.thickness = {T, T, T, T, T, T};
    opt.absorber.use_pml(T, kDefaultPmlReflection, cert.vp_max, a, 20);
    opt.absorber.pml.form = PmlForm::Octahedral;
    opt.absorber.pml.positive_fallback = false;
    opt.absorber.pml.multiaxial = multi ? kMultiaxialFromMedium : 0.0;
    opt.absorber.pml.anisotropic = !multi; // unaided: run it anyway, to see it grow
    Engine<float, Kokkos::DefaultExecutionSpace> eng(sites, opt);
    REQUIRE(std::string(eng.absorber()) == "PML");
    CHECK(eng.pml_multiaxial() == Approx(multi ? kMultiaxialMargin * need : 0.0));
    start_from_bump(eng, n);
    auto energy = [&] { return interior_kinetic_energy(eng, n, T); };
    double early = 0, late = 0, end = 0; // early: the first 500 steps' largest
    for (int s = 1; s <= steps; ++s) {
      eng.step();
      if (s % 250 == 0) {
        const double e = energy();
        end = e;
        if (!std::isfinite(e))
          break;
        if (s <= 500)
          early = std::max(early, e);
        if (s > steps / 2)
          late = std::max(late, e);
      }
    }
    INFO((multi ? "multi-axial " : "separable ")
         << eng.pml_multiaxial() << " (need " << need << "): interior energy, largest in the "
         << "first 500 steps " << early << ", in the second half " << late << ", at the end "
         << end);
    CHECK(need > 0.3);
    REQUIRE(early > 0);
    if (multi) {
      CHECK(late < 1e-6 * early);
      CHECK(end < 1e-8 * early);
    } else {
      CHECK(!(end < 1e3 * early)); // grew (or overflowed)
    }
  }
}
