// Per-cell anisotropic models ([model] mode = "thomsen" / "cij"): each model
// point's medium against vti_thomsen called directly, the certificate by
// groups against certifying every point, the sites' media, the refusals.
#include "dlm/lattice/certificate.hpp"
#include "dlm/medium/cell_media.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/scene/scene.hpp"
#include "own_box_medium.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <map>

using namespace dlm;
using Catch::Contains;
namespace fs = std::filesystem;

namespace {

constexpr int kN = 4;        // model points per axis
constexpr double kStep = 20; // m

struct Point {
  double vp0, vs0, rho, eps, delta, gamma, tilt, azimuth;
};

// A graded TTI model: vp0 grows with depth at a fixed vs0 / vp0, the tilt
// with x, the azimuth with y; everything else is constant.
Point tti(int i, int j, int k) {
  const double vp0 = 3000 + 150 * k;
  return {vp0, vp0 / 2, 2200, 0.2, 0.1, 0.15, 15.0 * i, 20.0 * j};
}

void write_fields(const fs::path &file, const std::map<std::string, std::vector<double>> &fields) {
  const hid_t f = H5Fcreate(file.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[3] = {kN, kN, kN};
  for (const auto &[name, v] : fields) {
    const hid_t sp = H5Screate_simple(3, dims, nullptr);
    const hid_t d =
        H5Dcreate2(f, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(sp);
  }
  const double spacing[3] = {kStep, kStep, kStep};
  const hsize_t three = 3;
  const hid_t asp = H5Screate_simple(1, &three, nullptr);
  const hid_t at = H5Acreate2(f, "spacing", H5T_NATIVE_DOUBLE, asp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(at, H5T_NATIVE_DOUBLE, spacing);
  H5Aclose(at);
  H5Sclose(asp);
  H5Fclose(f);
}

void write_thomsen(const fs::path &file, Point (*model)(int, int, int)) {
  std::map<std::string, std::vector<double>> f;
  for (const char *n : {"vp0", "vs0", "rho", "epsilon", "delta", "gamma", "tilt", "azimuth"})
    f[n].resize(kN * kN * kN);
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j)
      for (int k = 0; k < kN; ++k) {
        const Point p = model(i, j, k);
        const std::size_t q = (std::size_t(i) * kN + j) * kN + k;
        f["vp0"][q] = p.vp0;
        f["vs0"][q] = p.vs0;
        f["rho"][q] = p.rho;
        f["epsilon"][q] = p.eps;
        f["delta"][q] = p.delta;
        f["gamma"][q] = p.gamma;
        f["tilt"][q] = p.tilt;
        f["azimuth"][q] = p.azimuth;
      }
  write_fields(file, f);
}

fs::path temp_dir(const std::string &name) {
  const fs::path d = fs::temp_directory_path() / ("dlm_test_cell_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A 16^3 grid at 5 m: model points every 4 sites.
std::string scene_text(const fs::path &model, const std::string &mode) {
  return "[grid]\nspacing = 5.0\npoints = [16, 16, 16]\n[time]\nduration = 0.01\n"
         "[model]\nfile = \"" +
         model.string() + "\"\nmode = \"" + mode +
         "\"\n[[source]]\nposition = [30.0, 30.0, 30.0]\nf0 = 20.0\n[boundary]\nthickness = 0\n";
}

} // namespace

TEST_CASE("a per-cell TTI model: each point's medium, certified by groups", "[cell]") {
  const fs::path dir = temp_dir("tti");
  write_thomsen(dir / "tti.h5", tti);
  const Scene scene = parse_scene(scene_text(dir / "tti.h5", "thomsen"), "tti");
  const StiffnessInversion inv(5.0);
  const CellModel cm = read_cell_model(*scene.model, inv);
  CHECK(cm.cells == std::size_t(kN * kN * kN));
  // vp0 only scales C (fixed vs0 / vp0, rho): one group per (tilt, azimuth),
  // and at tilt 0 (i = 0) the azimuth turns a VTI medium into itself.
  CHECK(cm.groups == 1 + (kN - 1) * kN);
  // Every point's C is vti_thomsen's, and the grouped dt_max and fastest qP
  // are those of certifying every point on its own.
  double dt_direct = INFINITY, vp_direct = 0, worst_c = 0;
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j)
      for (int k = 0; k < kN; ++k) {
        const Point p = tti(i, j, k);
        const Medium m =
            vti_thomsen(p.vp0, p.vs0, p.rho, p.eps, p.delta, p.gamma, p.tilt, p.azimuth);
        const std::size_t q = (std::size_t(i) * kN + j) * kN + k;
        int c = 0;
        for (int a = 0; a < 6; ++a)
          for (int b = a; b < 6; ++b)
            worst_c = std::max(
                worst_c, std::abs(cm.grid.fields.at(cij_names()[c++])[q] - m.C(a, b)) / m.C(2, 2));
        const Certificate cert = certify(m, inv, inv.solve(m));
        REQUIRE(cert.stable);
        dt_direct = std::min(dt_direct, cert.dt_max);
        vp_direct = std::max(vp_direct, cert.vp_max);
      }
  CHECK(worst_c == 0.0);
  CHECK(std::abs(cm.dt_max / dt_direct - 1) < 1e-9);
  CHECK(std::abs(cm.vp_max / vp_direct - 1) < 1e-6);

  // The sites: at a model point, the point's own medium.
  const SceneMedium sm = build_scene_medium(scene);
  CHECK(sm.sites.rep == Representation::Full);
  CHECK(std::abs(sm.dt_max / dt_direct - 1) < 1e-9);
  const FccLayout &L = sm.sites.layout;
  const Point p = tti(1, 2, 1); // site (4, 8, 4) at (20, 40, 20) m; i + j + k even
  const Medium m = vti_thomsen(p.vp0, p.vs0, p.rho, p.eps, p.delta, p.gamma, p.tilt, p.azimuth);
  const Coefficients want = inv.solve(m);
  const Coefficients got = sm.sites.coefficients_at(std::size_t(L.index(4, 8, FccLayout::m_of(4))));
  double worst = 0, scale = 0;
  for (int c = 0; c < 21; ++c) {
    worst = std::max(worst, std::abs(got[c] - want[c]));
    scale = std::max(scale, std::abs(want[c]));
  }
  CHECK(worst < 1e-9 * scale);
  // Each rank of a decomposed run builds its own box alike.
  dlm::test::check_own_box_medium(scene, {2, 2, 1}, "TTI per cell");
}

TEST_CASE("per-cell models: an unstable or non-positive-definite point is refused", "[cell]") {
  const fs::path dir = temp_dir("bad");
  const StiffnessInversion inv(5.0);
  // vp0 / vs0 = 3, epsilon = 0.4: positive definite but lattice-unstable.
  write_thomsen(dir / "unstable.h5", [](int i, int j, int k) {
    Point p = tti(i, j, k);
    if (i == 1 && j == 2 && k == 3)
      p = {3000, 1000, 2000, 0.4, 0.0, 0.0, 0.0, 0.0};
    return p;
  });
  const Scene s1 = parse_scene(scene_text(dir / "unstable.h5", "thomsen"), "u");
  REQUIRE_THROWS_WITH(read_cell_model(*s1.model, inv),
                      Contains("point [1][2][3] at (20, 40, 60) m") &&
                          Contains("positive definite, but") && Contains("C (GPa"));
  // delta below its bound for vp0, vs0: no positive-definite C.
  write_thomsen(dir / "delta.h5", [](int i, int j, int k) {
    Point p = tti(i, j, k);
    if (i == 3 && j == 0 && k == 2)
      p.delta = -0.45;
    return p;
  });
  const Scene s2 = parse_scene(scene_text(dir / "delta.h5", "thomsen"), "d");
  REQUIRE_THROWS_WITH(read_cell_model(*s2.model, inv),
                      Contains("point [3][0][2] at (60, 0, 40) m") && Contains("delta = -0.45") &&
                          Contains("allowed"));
  // C_ij with a negative C44 at one point.
  std::map<std::string, std::vector<double>> f;
  const Medium iso = isotropic(3000, 1700, 2400);
  int c = 0;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b)
      f[cij_names()[c++]].assign(kN * kN * kN, iso.C(a, b));
  f["rho"].assign(kN * kN * kN, 2400);
  f["c44"][(std::size_t(2) * kN + 1) * kN + 0] = -1e9;
  write_fields(dir / "cij.h5", f);
  const Scene s3 = parse_scene(scene_text(dir / "cij.h5", "cij"), "c");
  REQUIRE_THROWS_WITH(read_cell_model(*s3.model, inv),
                      Contains("point [2][1][0] at (40, 20, 0) m") &&
                          Contains("not positive definite") && Contains("C (GPa"));
  // The same model without the bad point: one medium, so an indexed table.
  f["c44"][(std::size_t(2) * kN + 1) * kN + 0] = iso.C(3, 3);
  write_fields(dir / "cij.h5", f);
  const SceneMedium sm = build_scene_medium(s3);
  CHECK(sm.sites.rep == Representation::Indexed);
  CHECK(sm.sites.table.size() == 1);
  // Stiffer for x >= 40 m: a few distinct site media (the model is
  // interpolated between its points), and ranks of a 2 x 2 grid each hold
  // some of them; all of them pool their media into one table.
  for (int i = 2; i < kN; ++i)
    for (int q = 0; q < kN * kN; ++q)
      f["c11"][std::size_t(i) * kN * kN + q] = 1.2 * iso.C(0, 0);
  write_fields(dir / "cij.h5", f);
  const Scene s4 = parse_scene(scene_text(dir / "cij.h5", "cij"), "c");
  const SceneMedium two = build_scene_medium(s4);
  CHECK(two.sites.rep == Representation::Indexed);
  CHECK(two.sites.table.size() > 2);
  dlm::test::check_own_box_medium(s4, {2, 2, 1}, "C_ij per cell, two media");
  dlm::test::check_own_box_medium(s4, {4, 1, 1}, "C_ij per cell, two media");
}
