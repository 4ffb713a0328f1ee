// The stiffness inversion and the media it takes.
#include "dlm/lattice/stiffness.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace dlm;

namespace {

double rel(const Mat6 &a, const Mat6 &b) { return (a - b).norm() / b.norm(); }

} // namespace

TEST_CASE("the 21x21 map has full rank and a small condition number", "[stiffness]") {
  const StiffnessInversion inv(5.0);
  CHECK(inv.rank() == 21);
  INFO("condition number " << inv.condition_number());
  CHECK(inv.condition_number() < 50.0);
  CHECK(inv.condition_number() > 1.0);
}

TEST_CASE("coefficients reconstruct C to 1e-12", "[stiffness]") {
  for (double a : {1.0, 5.0, 12.5}) {
    const StiffnessInversion inv(a);
    const std::vector<Medium> media = {
        isotropic(3000, 1700, 2400),
        isotropic(2000, 500, 1800), // Poisson ratio 0.47: negative hexagonal b
        vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15),
        vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30.0, 20.0), // tilted TTI
        igel1995(3000, 2000, VoigtOrder::Paper),
        igel1995(3000, 2000, VoigtOrder::Standard),
    };
    for (const auto &m : media) {
      INFO(m.label << " a=" << a);
      const auto c = inv.solve(m);
      CHECK(rel(inv.reconstruct(c), m.C) < 1e-12);
    }
  }
}

TEST_CASE("isotropic coefficients follow the known closed form", "[stiffness]") {
  // Cubic symmetry forces equal coefficients within each kind; vp/vs = sqrt(3)
  // (lambda = mu) makes every hexagonal coefficient negative (method notes).
  const StiffnessInversion inv(5.0);
  const auto c = inv.solve(isotropic(std::sqrt(3.0) * 1000, 1000, 2000));
  for (int g = 1; g < kFirstHexGroup; ++g)
    CHECK(c[g] == Approx(c[0]).epsilon(1e-12));
  for (int g = kFirstHexGroup; g < kFirstPlanarGroup; ++g) {
    CHECK(c[g] == Approx(c[kFirstHexGroup]).epsilon(1e-12));
    CHECK(c[g] < 0);
  }
  for (int g = kFirstPlanarGroup; g < kCoefficientCount; ++g)
    CHECK(c[g] == Approx(c[kFirstPlanarGroup]).epsilon(1e-12));
}

TEST_CASE("Voigt and paper orders are two readings of one matrix", "[medium]") {
  const Mat6 &base = igel1995_base();
  const Mat6 std_from_paper = to_standard_voigt(base, VoigtOrder::Paper);
  // The paper's C44 pairs with e_xy^2: standard C66.
  CHECK(std_from_paper(5, 5) == base(3, 3));
  CHECK(std_from_paper(3, 3) == base(5, 5));
  CHECK(std_from_paper(0, 5) == base(0, 3)); // paper C14 (xx,xy) = standard C16
  CHECK(std_from_paper(3, 4) == base(5, 4)); // paper C65 (yz,xz) = standard C45
  CHECK(from_standard_voigt(std_from_paper, VoigtOrder::Paper) == base);
  CHECK(rel(std_from_paper, base) > 0.1); // they really are different media
  const Medium m = igel1995(3500, 2300, VoigtOrder::Paper);
  CHECK(m.C(2, 2) == Approx(2300 * 3500.0 * 3500.0).epsilon(1e-14));
  CHECK(parse_voigt_order("paper") == VoigtOrder::Paper);
  CHECK(parse_voigt_order("voigt") == VoigtOrder::Standard);
  CHECK_THROWS_AS(parse_voigt_order("xyz"), InputError);
}

TEST_CASE("rotation of C rotates the Christoffel velocities", "[medium]") {
  const Medium m = igel1995(3000, 2000, VoigtOrder::Standard);
  const Mat3 R = (Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())).toRotationMatrix();
  Medium r = m;
  r.C = rotate(m.C, R);
  for (const auto &n : sphere_directions(50)) {
    const Vec3 v = christoffel_velocities(m, n), vr = christoffel_velocities(r, R * n);
    CHECK((v - vr).norm() < 1e-9 * v.norm());
  }
  // VTI: qP along the symmetry axis is vp0, in the plane vp0 sqrt(1+2 eps).
  const Medium vti = vti_thomsen(3000, 1500, 2000, 0.2, 0.05, 0.1, 90.0, 0.0);
  CHECK(christoffel_velocities(vti, Vec3::UnitX())[2] == Approx(3000).epsilon(1e-12));
  CHECK(christoffel_velocities(vti, Vec3::UnitZ())[2] ==
        Approx(3000 * std::sqrt(1.4)).epsilon(1e-12));
}

TEST_CASE("a non-symmetric or non-positive-definite C is refused", "[medium]") {
  const StiffnessInversion inv(5.0);
  Medium m = isotropic(3000, 1700, 2400);
  Medium asym = m;
  asym.C(0, 4) = 1e9;
  REQUIRE_THROWS_AS(inv.solve(asym), InputError);
  REQUIRE_THROWS_WITH(inv.solve(asym), Catch::Contains("not symmetric") && Catch::Contains("C15"));
  Medium npd = m;
  npd.C(3, 3) = -1e9; // negative shear modulus C44
  REQUIRE_THROWS_WITH(inv.solve(npd),
                      Catch::Contains("not positive definite") && Catch::Contains("-1e+09"));
  Medium bad_rho = m;
  bad_rho.rho = 0.0;
  REQUIRE_THROWS_WITH(inv.solve(bad_rho), Catch::Contains("rho"));
  REQUIRE_THROWS_WITH(isotropic(3000, 2700, 2000), Catch::Contains("vs"));
}
