// The octahedral PML over many steps at a chosen time step (issue 33 point 3;
// perf/run_pml_stability.sh): a uniform isotropic box of n^3 points
// (vp 3000, vs 1730, rho 2000, a = 5 m), T-site layers on every face (edges
// and corners), the layer a scene without [boundary] gets (use_pml at 20 Hz:
// R 1e-3, the CFS shift of the scene), float, from a smooth random bump at
// rest. Prints the interior kinetic energy (sites outside the layers, from
// u - u(t - dt)) every `every` steps and the strict check of
// tests/test_pml.cpp: the second half under 1e-6 of the peak, the last
// quarter under the third.
//   dlm_pml_stability [n] [T] [steps] [dt fractions, e.g. 0.5,0.9] [every]
//                     [medium: iso | igel | igel-paper | vti0 | vti30 | vti60]
//                     [multi-axial ratio: a number, or "auto" (the lattice's
//                      octahedral_multiaxial_ratio), default 0]
// (the anisotropic media: Igel, Mora & Riollet 1995 in both Voigt orders;
// Thomsen VTI vp0 3000, vs0 1500, rho 2200, eps 0.2, delta 0.1, gamma 0.15,
// its axis tilted by 0, 30 or 60 degrees at azimuth 20).
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/verify/initial_field.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  const int n = argc > 1 ? std::atoi(argv[1]) : 40, T = argc > 2 ? std::atoi(argv[2]) : 12;
  const long steps = argc > 3 ? std::atol(argv[3]) : 100000;
  std::vector<double> fractions;
  std::stringstream fs(argc > 4 ? argv[4] : "0.5,0.9");
  for (std::string t; std::getline(fs, t, ',');)
    fractions.push_back(std::stod(t));
  const long every = argc > 5 ? std::atol(argv[5]) : 10000;
  const std::string medium = argc > 6 ? argv[6] : "iso";
  const double a = 5.0, f0 = 20;
  Medium med = isotropic(3000, 1730, 2000);
  if (medium == "igel")
    med = igel1995(3000, 2000, VoigtOrder::Standard);
  else if (medium == "igel-paper")
    med = igel1995(3000, 2000, VoigtOrder::Paper);
  else if (medium.rfind("vti", 0) == 0)
    med = vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, std::stod(medium.substr(3)), 20);
  else if (medium != "iso") {
    std::fprintf(stderr, "dlm_pml_stability: unknown medium %s\n", medium.c_str());
    return 2;
  }
  const StiffnessInversion inv(a);
  const Certificate cert = certify(med, inv, inv.solve(med));
  const double dt_max = cert.dt_max, vp = cert.vp_max;
  const std::string ratio_arg = argc > 7 ? argv[7] : "0";
  const double ratio = ratio_arg == "auto" ? kMultiaxialFromMedium : std::stod(ratio_arg);
  const SiteMedium sites = uniform_site_medium(med, a, {n, n, n});
  std::printf("# %d^3 points, %d-site octahedral PML on every face, medium %s, multi-axial ratio "
              "%s, float, %s x %d\n",
              n, T, medium.c_str(), ratio_arg.c_str(), Kokkos::DefaultExecutionSpace::name(),
              Kokkos::DefaultExecutionSpace().concurrency());
  for (double fr : fractions) {
    EngineOptions opt;
    opt.dt = fr * dt_max;
    opt.absorber.thickness = {T, T, T, T, T, T};
    opt.absorber.use_pml(T, kDefaultPmlReflection, vp, a, f0);
    opt.absorber.pml.form = PmlForm::Octahedral;
    opt.absorber.pml.multiaxial = ratio;
    opt.absorber.pml.positive_fallback = false;                    // this form or an error
    opt.absorber.pml.anisotropic = ratio != kMultiaxialFromMedium; // a ratio given: its stability
    Engine<float, Kokkos::DefaultExecutionSpace> eng(sites, opt);
    std::printf("# %s, multi-axial ratio %.4f (the medium needs %.4f)\n", eng.absorber(),
                eng.pml_multiaxial(), eng.pml_multiaxial_need());
    start_from_bump(eng, n);
    auto energy = [&] { return interior_kinetic_energy(eng, n, T); };
    double peak = 0, late = 0, third = 0, last = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (long s = 1; s <= steps; ++s) {
      eng.step();
      if (s % 100 == 0) {
        const double e = energy();
        peak = std::max(peak, e);
        if (s > steps / 2)
          late = std::max(late, e);
        if (s > 3 * steps / 4)
          last = std::max(last, e);
        else if (s > steps / 2)
          third = std::max(third, e);
        if (s % every == 0)
          std::printf("dt %.2f dt_max step %ld interior energy %.3e\n", fr, s, e);
        if (!std::isfinite(e) || e > 1e6 * std::max(peak, 1e-300)) {
          std::printf("dt %.2f dt_max step %ld interior energy %.3e: grows, stopped\n", fr, s, e);
          break;
        }
      }
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool strict = late < 1e-6 * peak && last <= third;
    std::printf("dt %.2f dt_max: peak %.3e, second half %.3e, last quarter %.3e (third %.3e): "
                "strict check %s, %.0f s\n",
                fr, peak, late, last, third, strict ? "passes" : "FAILS", wall);
    std::fflush(stdout);
  }
}
