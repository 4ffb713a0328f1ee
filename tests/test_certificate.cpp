// The stability certificate and dispersion, against the continuum.
#include "dlm/lattice/certificate.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace dlm;

TEST_CASE("D(k)/m tends to the Christoffel matrix / rho", "[certificate]") {
  const double a = 5.0;
  const StiffnessInversion inv(a);
  for (const auto &m : {isotropic(3000, 1700, 2400), igel1995(3000, 2000, VoigtOrder::Paper),
                        igel1995(3000, 2000, VoigtOrder::Standard)}) {
    const auto c = inv.solve(m);
    const Stencil st = build_stencil(inv.springs(), c);
    const double mass = m.rho * 2 * a * a * a;
    for (const auto &n : sphere_directions(20)) {
      const double ka = 1e-4;
      const Vec3 k = (ka / a) * n;
      const Eigen::Matrix3cd D = dynamical_matrix(st, a, k) / mass;
      const Mat3 G = christoffel(m.C, k) / m.rho; // Gamma(k) = C_ijkl k_j k_l
      INFO(m.label);
      CHECK((D.real() - G).norm() < 1e-8 * G.norm());
      // Centrosymmetry: the sine terms cancel pairwise (to rounding, ~eps/(ka)).
      CHECK(D.imag().norm() < 1e-10 * G.norm());
    }
  }
}

TEST_CASE("isotropic Courant limit is 1.069 for every Poisson ratio", "[certificate]") {
  const StiffnessInversion inv(5.0);
  for (double nu : {0.0, 0.1, 0.25, 0.3, 0.4, 0.45, 0.49}) {
    const double vs = 1000.0, vp = vs * std::sqrt((2 - 2 * nu) / (1 - 2 * nu));
    const Medium m = isotropic(vp, vs, 2000);
    const auto cert = certify(m, inv, inv.solve(m));
    INFO("nu = " << nu << ": " << cert.verdict);
    CHECK(cert.stable);
    CHECK(cert.vp_max == Approx(vp).epsilon(1e-9));
    CHECK(std::round(cert.courant * 1e3) / 1e3 == Approx(1.069).margin(1e-12));
    CHECK(cert.dt_max == Approx(cert.courant * 5.0 / vp).epsilon(1e-12));
  }
}

TEST_CASE("the Igel medium is certified stable in both orders", "[certificate]") {
  const StiffnessInversion inv(5.0);
  for (auto order : {VoigtOrder::Paper, VoigtOrder::Standard}) {
    const Medium m = igel1995(3000, 2000, order);
    const auto cert = certify(m, inv, inv.solve(m));
    INFO(cert.verdict);
    CHECK(cert.stable);
    CHECK(cert.min_eig_ratio > -1e-12);
    CHECK(cert.courant > 1.0);
    CHECK(cert.courant < 1.3);
  }
}

TEST_CASE("a strongly anisotropic, positive-definite medium is refused", "[certificate]") {
  const StiffnessInversion inv(5.0);
  const Medium m = vti_thomsen(3000, 1000, 2000, 0.4, 0.0, 0.0);
  REQUIRE_NOTHROW(validate(m)); // C is positive definite...
  const auto cert = certify(m, inv, inv.solve(m));
  INFO(cert.verdict);
  CHECK_FALSE(cert.stable); // ...but the lattice is not
  CHECK(cert.min_eig_ratio < -1e-3);
  CHECK(cert.growth_rate > 0);
  // Its growth rate is that of the negative eigenvalue at the reported k.
  const Vec3 e =
      dynamical_eigenvalues(build_stencil(inv.springs(), inv.solve(m)), 5.0, cert.k_at_min);
  CHECK(cert.growth_rate == Approx(std::sqrt(-e[0] / cert.mass)).epsilon(1e-12));
  REQUIRE_THROWS_AS(require_stable(cert), InputError);
  REQUIRE_THROWS_WITH(require_stable(cert), Catch::Contains("positive definite, but") &&
                                                Catch::Contains("unstable") &&
                                                Catch::Contains("k*a/pi"));
  // Weak anisotropy of the same family passes.
  const Medium weak = vti_thomsen(3000, 1500, 2000, 0.1, 0.05, 0.05);
  CHECK(certify(weak, inv, inv.solve(weak)).stable);
}

TEST_CASE("the Verlet limit is sharp for the certified largest eigenvalue", "[certificate]") {
  // Verlet amplification of a mode with omega^2 = lambda/m: |G| = 1 iff
  // dt^2 lambda/m <= 4; check the certificate's dt_max sits on that edge.
  const StiffnessInversion inv(5.0);
  const Medium m = igel1995(3000, 2000, VoigtOrder::Paper);
  const auto c = inv.solve(m);
  const auto cert = certify(m, inv, c);
  const Vec3 e = dynamical_eigenvalues(build_stencil(inv.springs(), c), 5.0, cert.k_at_max);
  CHECK(e[2] == Approx(cert.lambda_max).epsilon(1e-14));
  CHECK(cert.dt_max * cert.dt_max * cert.lambda_max / cert.mass == Approx(4.0).epsilon(1e-12));
  // No sampled wavevector beats the refined maximum.
  for (const auto &n : sphere_directions(200))
    for (double q : {0.5, 0.8, 1.0})
      CHECK(dynamical_eigenvalues(build_stencil(inv.springs(), c), 5.0, q * M_PI / 5.0 * n)[2] <=
            cert.lambda_max * (1 + 1e-12));
}

TEST_CASE("phase error matches the notes and converges at second order", "[certificate]") {
  const StiffnessInversion inv(5.0);
  const Medium m = isotropic(std::sqrt(3.0) * 1000, 1000, 2000);
  const auto c = inv.solve(m);
  const auto p10 = phase_error(m, inv, c, 10.0, 800);
  const auto p20 = phase_error(m, inv, c, 20.0, 800);
  // qP at 10 points per wavelength: about -2.2 to -2.8 % (slow lattice waves).
  CHECK(p10.max[2] < -0.021);
  CHECK(p10.min[2] > -0.029);
  // Second order: halving the spacing quarters the error (to ~5 %).
  CHECK(p20.mean[2] / p10.mean[2] == Approx(0.25).epsilon(0.05));
  CHECK(p20.mean[0] / p10.mean[0] == Approx(0.25).epsilon(0.05));
}
