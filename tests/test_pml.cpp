// The PML's tests: its echo per incidence angle and wave type against a
// reflection-free reference (tests/pml_reflection.hpp), its interior energy
// falling in a closed box (tests/pml_decay.hpp), the fallbacks to the
// sponge, a sponge in its layers, the positive per-site form, and a rank's
// window. The scans behind perf/RESULTS.md run from perf/pml_echo.cpp and
// perf/pml_decay.cpp.
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/positive_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/scene/scene.hpp"
#include "dlm/scene/source.hpp"
#include "dlm/verify/initial_field.hpp"
#include "execspaces.hpp"
#include "pml_decay.hpp"
#include "pml_layer.hpp"
#include "pml_reflection.hpp"

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace dlm;
using namespace dlm::test;

// The positive stretched-spring PML, 12 sites, 10 points per wavelength.
// Without multi-axial damping it is perfectly matched: P, SH and P-SV (which
// made the difference form grow) echo at most 0.3 % of the incident wave at
// 0-60 degrees (issue 14's target there; the whole table, 5-20 ppw and 75
// degrees, is perf/run_pml_echo.sh's). The default adds the multi-axial
// damping that keeps anisotropic media stable, which is not matched: it
// holds 0.3 % at 0 and 30 degrees for P and SH and at 0 for P-SV, and at
// 60 degrees P-SV rises to about 1.5 % (perf/RESULTS.md, "A positive
// per-site form"); checked here at those measured bounds, 1.3x.
TEST_CASE("the PML's echo stays under 0.3 % matched, and under the measured bounds (up to 2 %) "
          "multi-axial, at 0, 30 and 60 degrees, 10 points per wavelength",
          "[boundary][pml][slow]") {
  const std::vector<double> angles{0, 30, 60};
  const Medium iso = isotropic(3000, 1730, 2000);
  for (bool matched : {true, false}) {
    Layer lay;
    if (matched)
      lay.multiaxial = 0;
    for (Wave w : {Wave::P, Wave::SH, Wave::PSV}) {
      const auto r = reflection(iso, w, 10, lay, angles);
      for (std::size_t k = 0; k < angles.size(); ++k) {
        INFO(wave_name(w) << " at " << angles[k] << " degrees, multi-axial " << lay.multiaxial
                          << ": echo " << r.R[k]);
        double bound = 0.003;
        if (!matched && angles[k] > 45)
          bound = 0.02; // measured (RESULTS): P 0.39 %, SH 1.1 %, P-SV 1.5 %
        else if (!matched && w == Wave::PSV && angles[k] > 15)
          bound = 0.005; // measured: 0.36 %
        CHECK(r.R[k] < bound);
      }
    }
  }
}

// The octahedral PML (engine/octahedral_pml.hpp), 12 sites, matched (no
// multi-axial damping), 10 points per wavelength, isotropic: its echo at 0,
// 30 and 60 degrees under the values measured in this geometry, 1.3x
// (perf/RESULTS.md, "The octahedral PML"): P 0.15 %, SH 0.48 %, P-SV 0.35 %
// at their worst angle (the scan, which waits for the 75-degree echo, also
// catches later arrivals: P up to 0.88 %). Issue 33 asks 0.3 %: not met by SH.
TEST_CASE("the octahedral PML's echo at 10 points per wavelength", "[boundary][pml][slow]") {
  const std::vector<double> angles{0, 30, 60};
  Layer lay;
  lay.form = PmlForm::Octahedral;
  lay.multiaxial = 0;
  for (Wave w : {Wave::P, Wave::SH, Wave::PSV}) {
    const auto r = reflection(isotropic(3000, 1730, 2000), w, 10, lay, angles);
    const double bound = w == Wave::P ? 0.0019 : w == Wave::SH ? 0.0063 : 0.0046;
    for (std::size_t k = 0; k < angles.size(); ++k) {
      INFO(wave_name(w) << " at " << angles[k] << " degrees: echo " << r.R[k]);
      CHECK(r.R[k] < bound);
    }
  }
}

// An anisotropic medium's layers are the sponge (the PML is refused over
// them: perf/RESULTS.md, "The PML in a long scene"), 30 sites by default.
// Its echo at 10 points per wavelength, 0 and 30 degrees, in Igel's medium
// (Voigt order) and VTI tilted by 60 degrees, at the values measured in
// this geometry with a margin of 1.3x (perf/RESULTS.md, "Echoes in
// anisotropic media"; the scan over 0-75 degrees waits longer and also
// catches later paths, up to 1.8x more for P). Off the axes the mirror
// receiver is only near the specular path in these media, so the oblique
// values are a check, not a true reflection coefficient.
TEST_CASE("the default sponge's echo in Igel's medium and tilted VTI, 10 points per wavelength",
          "[boundary][pml][slow]") {
  const std::vector<double> angles{0, 30};
  const std::vector<Medium> media = layer_media();
  struct Case {
    int medium;
    Wave wave;
    double bound[2]; // % at 0 and 30 degrees, measured x 1.3
  };
  for (const Case &c : {Case{1, Wave::P, {0.27, 0.64}}, Case{1, Wave::SH, {0.65, 2.5}},
                        Case{1, Wave::PSV, {1.9, 3.4}}, Case{4, Wave::P, {0.14, 0.17}},
                        Case{4, Wave::SH, {1.2, 1.6}}, Case{4, Wave::PSV, {3.8, 3.6}}}) {
    Layer lay;
    lay.pml = false;
    lay.thickness = kDefaultAbsorbingThickness;
    const auto r = reflection(media[std::size_t(c.medium)], c.wave, 10, lay, angles);
    for (std::size_t k = 0; k < angles.size(); ++k) {
      INFO(media[std::size_t(c.medium)].label << ", " << wave_name(c.wave) << " at " << angles[k]
                                              << " degrees: echo " << 100 * r.R[k] << " %");
      CHECK(100 * r.R[k] < c.bound[k]);
      CHECK(r.R[k] > 1e-5); // the layers did reflect something: the runs differ
    }
  }
}

// Stability: layers on every face (edges and corners too) of a small box
// holding a smooth random pulse (tests/pml_decay.hpp); with no source the
// kinetic energy of the interior (outside the layers) must fall away, in an
// isotropic, a triclinic (Igel, both Voigt orders) and VTI tilted by 30 and
// 60 degrees; with `surface`, under a free surface instead of the top layer.
// A short run: the last quarter's energy must stay under 1e-2 of the peak
// and under the second quarter's: falling, not growing. The long runs'
// stricter check (absorbed and still falling) is perf/pml_decay.cpp's.
static void check_pml_stability_of(const StabilityMedium &M, int steps, int n, int T, bool surface,
                                   const Layer &lay = Layer{}) {
  const InteriorEnergy e = interior_energy_of(M, steps, n, T, surface, false, lay);
  INFO(M.label << ": interior kinetic energy, peak " << e.peak << ", largest in the second quarter "
               << e.second << ", in the second half " << e.late << ", in the third quarter "
               << e.third << ", in the last quarter " << e.last);
  REQUIRE(e.peak > 0);
  CHECK(e.last < 1e-2 * e.peak);
  CHECK(e.last < e.second);
}

static void check_pml_stability(int steps, int n, int T, bool surface = false,
                                const std::string &media = "") {
  // `media`, e.g. "01": which of layer_media() (all if empty).
  int index = -1;
  for (const Medium &med : layer_media()) {
    ++index;
    if (!media.empty() && media.find(std::to_string(index)) == std::string::npos)
      continue;
    check_pml_stability_of(stability_medium(med, n), steps, n, T, surface);
  }
}

// The thrust-fold model (scale mode over Igel in the paper order, vp 2100 to
// 6000 m/s: a scaled medium, so one positive form scaled) on n^3 points.
static StabilityMedium thrust_fold_medium(int n) {
  const std::string text =
      "[grid]\nspacing = 5.0\npoints = [" + std::to_string(n) + ", " + std::to_string(n) + ", " +
      std::to_string(n) +
      "]\n[time]\nduration = 1.0\n[model]\ngenerate = \"thrust_fold\"\nmode = \"scale\"\n"
      "base = { type = \"igel1995\", vp = 3000.0, rho = 2000.0, order = \"paper\" }\n"
      "[[source]]\nposition = [50.0, 50.0, 50.0]\nf0 = 10.0\n[boundary]\nthickness = 0\n";
  const Scene scene = parse_scene(text, "thrust fold");
  SceneMedium sm = build_scene_medium(scene, std::nullopt);
  return {"thrust fold (scaled Igel, paper order)", std::move(sm.sites), sm.vp_max, sm.dt_max};
}

// The default layer (the positive form, multi-axial 0.05) over 2000 steps in
// the five media: the interior energy falls, where the lattice's own springs
// grew (isotropic) or blew up within hundreds of steps (the others). That it
// keeps falling over 10 000 and 100 000 steps is perf/run_pml_decay.sh's
// (perf/RESULTS.md, "A positive per-site form"). These are
// 5-site layers, a check of the positive form: a 12-site Igel (Voigt order)
// layer grows within 4000 steps, and the scene's setting is the test after
// the next.
TEST_CASE("the PML's interior energy falls for 2000 steps in five media", "[boundary][pml][slow]") {
  check_pml_stability(2000, 20, 5, false);
}

// The octahedral PML, matched, 5-site layers on every face, 2000 steps: the
// interior energy falls in the isotropic medium and in VTI tilted by 30 and
// 60 degrees. Igel's medium grows (both orders; with multi-axial damping
// 0.05 the paper order falls, the Voigt order grows up to 0.4), so the
// form is offered over isotropic media only (perf/RESULTS.md, "The
// octahedral PML").
TEST_CASE("the octahedral PML's interior energy falls for 2000 steps", "[boundary][pml][slow]") {
  Layer lay;
  lay.form = PmlForm::Octahedral;
  lay.multiaxial = 0;
  const auto media = layer_media();
  for (std::size_t m : {0, 3, 4})
    check_pml_stability_of(stability_medium(media[m], 20), 2000, 20, 5, false, lay);
}

// The same under a free surface (the five other faces layered), isotropic
// and Igel (Voigt order).
TEST_CASE("the PML's interior energy falls for 2000 steps under a free surface",
          "[boundary][pml][slow]") {
  check_pml_stability(2000, 20, 5, true, "01");
}

// The scene's setting: the default 12-site layer, 40^3 points, a CFS shift
// of pi x 6 Hz (a scene's 6 Hz source; the box above uses pi x 60 Hz), under
// a free surface (five faces layered, their edges and corners). The 5-site
// box hid that a layer this thick grows without enough multi-axial damping,
// isotropic too, and faster the lower the shift (perf/RESULTS.md, "The PML
// in the scene's setting"): at ratio 0.02 instead of the default 0.05 the
// energy fell to 5e-6 of its peak by step 8000, then grew to 1.2e-2 of it
// at 13 600; with none (pi x 15 Hz) to 33x the peak at 12 000. 14 000 steps: long
// enough for that growth to fail the test (about 3 min on 2 threads; layers
// on every face, which grew more slowly, are `dlm_pml_decay --box 40,12`).
TEST_CASE("the scene's PML (12 sites, shift pi x 6 Hz) under a free surface lets an isotropic "
          "interior's energy fall",
          "[boundary][pml][slow]") {
  const int n = 40, T = 12, steps = 14000;
  Layer lay;
  lay.alpha = 0.1; // of pi x 60 Hz
  check_pml_stability_of(stability_medium(isotropic(3000, 1730, 2000), n), steps, n, T, true, lay);
}

// The thrust-fold model: its layers hold the medium at many scales, where
// the PML's positive form is not exact and the layer grew (1e247 in 2000
// steps), so the engine refuses it there (PmlUnavailable) and, asked to,
// falls back to the sponge and says why.
TEST_CASE("a PML over the thrust-fold model is refused, or falls back to the sponge if asked to",
          "[boundary][pml]") {
  const StabilityMedium M = thrust_fold_medium(20);
  EngineOptions opt;
  opt.dt = 0.5 * M.dt_max;
  opt.absorber.thickness = {5, 5, 5, 5, 5, 5};
  opt.absorber.use_pml(5, 1e-3, M.vmax, 5.0, M.vmax / 50);
  opt.absorber.pml.anisotropic = true; // the rule under test here is the uniform medium
  REQUIRE_THROWS_AS((Engine<double, Kokkos::DefaultExecutionSpace>(M.sites, opt)),
                    std::invalid_argument);
  opt.absorber.pml.fallback_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, 5, M.vmax, 5.0);
  Engine<double, Kokkos::DefaultExecutionSpace> eng(M.sites, opt);
  CHECK(std::string(eng.absorber()) == "sponge");
  CHECK(eng.absorber_note().find("one uniform medium") != std::string::npos);
}

// An anisotropic layer: a scene's PML over Igel (Voigt order) grew after
// some 11 000 steps (perf/RESULTS.md, "The PML in a long scene"), so the
// engine refuses one unless asked to (PmlOptions::anisotropic) and,
// asked to, falls back to the sponge and says why; an isotropic layer runs.
TEST_CASE("a PML over an anisotropic layer falls back to the sponge unless asked for",
          "[boundary][pml]") {
  const double a = 5.0;
  for (bool iso : {false, true}) {
    const StabilityMedium M = stability_medium(
        iso ? isotropic(3000, 1730, 2000) : igel1995(3000, 2000, VoigtOrder::Standard), 20);
    const SiteMedium &sites = M.sites;
    EngineOptions opt;
    opt.dt = 0.5 * M.dt_max;
    opt.absorber.thickness = {5, 5, 5, 5, 5, 5};
    opt.absorber.use_pml(5, 1e-3, 3000.0, a, 20.0);
    if (!iso)
      REQUIRE_THROWS_AS((Engine<double, Kokkos::DefaultExecutionSpace>(sites, opt)),
                        std::invalid_argument);
    opt.absorber.pml.fallback_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, 5, 3000.0, a);
    Engine<double, Kokkos::DefaultExecutionSpace> eng(sites, opt);
    CHECK(std::string(eng.absorber()) == (iso ? "PML" : "sponge"));
    if (!iso) {
      CHECK(eng.absorber_note().find("isotropic") != std::string::npos);
      opt.absorber.pml.anisotropic = true;
      Engine<double, Kokkos::DefaultExecutionSpace> asked(sites, opt);
      CHECK(std::string(asked.absorber()) == "PML");
    }
  }
}

// A sponge in the PML's layers (AbsorberOptions::sponge_eta_max with pml):
// the damped update u+ = (2u - (1 - g) u- + dt^2 f/m) / (1 + g) must divide
// the PML's force difference f~ - f by 1 + g as it divides f. One step from
// rest (u- = u) of four engines on one field: A (PML and sponge), B (sponge),
// C (PML), D (neither). Then B - u = dt^2 f / (m (1 + g)) and D - u =
// dt^2 f / m give 1 / (1 + g) per site without knowing g, and A - B must be
// (C - D) / (1 + g). Undivided, A - B = C - D, off by g (up to 0.3 here).
TEST_CASE("a sponge in the PML's layers divides the PML's force difference as it divides the force",
          "[boundary][pml]") {
  const int n = 20, T = 5;
  const StabilityMedium M = stability_medium(isotropic(3000, 1730, 2000), n);
  const double eta = absorbing_eta_max(kDefaultAbsorbingStrength, T, M.vmax, M.sites.spacing);
  auto step_once = [&](bool pml, bool sponge) {
    EngineOptions opt;
    opt.dt = 0.5 * M.dt_max;
    opt.absorber.thickness = {T, T, T, T, T, T};
    if (pml)
      opt.absorber.use_pml(T, 1e-3, M.vmax, M.sites.spacing, 60.0);
    opt.absorber.sponge_eta_max = sponge ? eta : 0.0;
    Engine<double, Kokkos::DefaultExecutionSpace> eng(M.sites, opt);
    REQUIRE(std::string(eng.absorber()) == (pml ? "PML" : sponge ? "sponge" : "none"));
    const FccLayout &L = eng.layout();
    auto hx = Kokkos::create_mirror_view(eng.state().ux);
    std::mt19937 gen(5);
    std::normal_distribution<double> nd;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int m = 1; m <= n / 2; ++m)
          hx(L.index(i, j, m)) = 1 + 0.1 * nd(gen); // everywhere, the layers too
    Kokkos::deep_copy(eng.state().ux, hx);
    Kokkos::deep_copy(eng.state().px, hx);
    eng.step();
    auto next = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().ux);
    std::vector<double> out(hx.extent(0));
    for (std::size_t s = 0; s < out.size(); ++s)
      out[s] = next(s) - hx(s); // every engine starts from the same field (seed 5)
    return out;
  };
  const auto A = step_once(true, true), B = step_once(false, true), C = step_once(true, false),
             D = step_once(false, false);
  double pml_scale = 0, force_scale = 0;
  for (std::size_t s = 0; s < A.size(); ++s) {
    pml_scale = std::max(pml_scale, std::abs(C[s] - D[s]));
    force_scale = std::max(force_scale, std::abs(D[s]));
  }
  REQUIRE(pml_scale > 1e-6 * force_scale); // the PML's passes changed the step
  double worst = 0, damped = 1;
  int compared = 0;
  for (std::size_t s = 0; s < A.size(); ++s) {
    if (std::abs(C[s] - D[s]) < 1e-3 * pml_scale || std::abs(D[s]) < 1e-3 * force_scale)
      continue;
    const double inv = B[s] / D[s]; // 1 / (1 + g)
    damped = std::min(damped, inv);
    worst = std::max(worst, std::abs((A[s] - B[s]) - (C[s] - D[s]) * inv) / pml_scale);
    ++compared;
  }
  INFO(compared << " sites compared, smallest 1 / (1 + g) " << damped
                << ", largest mismatch over the PML's largest change " << worst);
  REQUIRE(compared > 100);
  CHECK(damped < 0.9); // the sponge is on where the PML acts
  CHECK(worst < 1e-9);
}

// A uniform layer around a heterogeneous interior (a stiffer box in an
// isotropic medium, 2 sites from the layers' region): the PML runs, and the
// interior energy falls (its last quarter under its second) and ends within
// 1.5x of the sponge's (both keep a few tenths of the peak over 2000 steps:
// waves that the box holds, not the layers; the uniform medium without the
// box falls to 1 %).
TEST_CASE("the PML around a heterogeneous interior lets the energy fall, to within 1.5x of the "
          "sponge's",
          "[boundary][pml]") {
  const int n = 24;
  const std::string text =
      "[grid]\nspacing = 5.0\npoints = [24, 24, 24]\n[time]\nduration = 1.0\n"
      "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1730.0\nrho = 2000.0\n"
      "[[medium]]\nregion = \"box\"\nmin = [45.0, 45.0, 45.0]\nmax = [70.0, 70.0, 70.0]\n"
      "type = \"isotropic\"\nvp = 3300.0\nvs = 1800.0\nrho = 2200.0\n"
      "[lattice]\nrepresentation = \"full\"\n"
      "[[source]]\nposition = [60.0, 60.0, 60.0]\nf0 = 10.0\n[boundary]\nthickness = 0\n";
  const Scene scene = parse_scene(text, "inclusion");
  SceneMedium sm = build_scene_medium(scene, std::nullopt);
  const StabilityMedium M{"a stiffer box in isotropic", std::move(sm.sites), sm.vp_max, sm.dt_max};
  const InteriorEnergy pml = interior_energy_of(M, 2000, n, 5, false),
                       sponge = interior_energy_of(M, 2000, n, 5, false, true);
  INFO("interior kinetic energy: PML peak " << pml.peak << ", second quarter " << pml.second
                                            << ", last quarter " << pml.last
                                            << "; sponge last quarter " << sponge.last);
  REQUIRE(pml.peak > 0);
  CHECK(pml.last < pml.second);
  CHECK(pml.last < 1.5 * sponge.last);
}

static const std::vector<Medium> &local_form_media() {
  static const std::vector<Medium> media{isotropic(3000, 1730, 2000),
                                         igel1995(3000, 2000, VoigtOrder::Standard),
                                         igel1995(3000, 2000, VoigtOrder::Paper),
                                         vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30, 20),
                                         vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 60, 20)};
  return media;
}

// Why a stretch need not keep the layer positive: with the hexagonal angles'
// negative stiffness the per-site form Q is indefinite, even for an isotropic
// medium. Only the sum over all sites is positive (the certificate);
// stretching some arms' parts upsets that balance. Q is checked first
// against the lattice's own stencil (another code path): its symbol must be
// the stencil's K(k) = sum_d K_d exp(i k.d). The extreme eigenvalues are in
// the INFO (`dlm_tests "[pml-local-form]" -s` prints them).
TEST_CASE("the lattice's per-site spring form has the stencil's symbol and is indefinite",
          "[lattice][pml][pml-local-form]") {
  const double a = 5.0;
  const SpringSet set(a);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> ud(-M_PI, M_PI);
  for (const Medium &med : local_form_media()) {
    const Coefficients c = StiffnessInversion(a).solve(med);
    const Eigen::MatrixXd Q = per_site_form(set, c);
    const Stencil st = build_stencil(set, c);
    for (int t = 0; t < 20; ++t) {
      const Vec3 k(ud(gen), ud(gen), ud(gen));
      Eigen::Matrix3cd K = st.self.cast<std::complex<double>>();
      for (int q = 0; q < kStencilCount; ++q) {
        const Offset &d = stencil_offsets()[q];
        K += std::exp(std::complex<double>(0, k[0] * d[0] + k[1] * d[1] + k[2] * d[2])) *
             st.neighbour[q].cast<std::complex<double>>();
      }
      CHECK((form_symbol(Q, k) - K).norm() < 1e-9 * K.norm());
    }
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q).eigenvalues();
    int negative = 0;
    for (int k = 0; k < 36; ++k)
      negative += ev[k] < -1e-9 * ev[35];
    INFO(med.label << ": per-site form eigenvalues " << ev[0] << " .. " << ev[35] << ", "
                   << negative << " negative of 36");
    CHECK(ev[0] < 0);
  }
}

// A positive per-site form for the lattice (lattice/positive_form.hpp): for
// each medium, Q' = Q + N with N a null form (its symbol is zero at k where
// none was sampled) and Q' positive definite: asked for tau = 1e-3, its
// smallest eigenvalue at least 0.9e-3 of Q's largest. Prints how far the
// projections got for tau = 0, 1e-3 and 1e-2, at most 4000 iterations each.
TEST_CASE("a positive per-site form for the lattice (sum of squares)", "[lattice][pml]") {
  const double a = 5.0;
  const SpringSet set(a);
  const Eigen::MatrixXd &Z = null_forms();
  std::printf("null forms: %d of 666\n", int(Z.cols()));
  REQUIRE(Z.cols() > 0);
  const int iterations = 4000;
  for (const Medium &med : local_form_media()) {
    const Eigen::MatrixXd Q = per_site_form(set, StiffnessInversion(a).solve(med));
    for (double tau : {0.0, 1e-3, 1e-2}) {
      const PositiveForm P = positive_per_site_form(Q, tau, iterations);
      std::printf("%s: tau %.0e: %d projections, gap %.3e, smallest eigenvalue %.4e of "
                  "lambda_max(Q)\n",
                  med.label.c_str(), tau, P.iterations, P.gap, P.smallest);
      std::fflush(stdout);
      if (tau == 1e-3) {
        CHECK(P.smallest > 0.9e-3);
        const Eigen::MatrixXd N = P.form - Q;
        for (const Vec3 &k : {Vec3(0.3, -1.1, 2.0), Vec3(2.9, 0.05, -0.7), Vec3(1e-3, 2e-3, 0)})
          CHECK(form_symbol(N, k).norm() < 1e-9 * Q.norm() * std::min(1.0, k.squaredNorm()));
      }
    }
  }
}

// A decomposed run's PML (PmlWindow): each rank's tables over its window,
// fed the whole grid's displacement kPmlReach beyond the box (what the
// engine's exchange gives it; the window's own halo rows stay zero), give its
// box's sites the same correction as one process's tables, to the bit, over
// two steps (the memory too). Under a free surface, layers on x, y and z+,
// over 2 x 2 boxes and over 1 x 6 boxes of 4 points (the thinnest allowed);
// and y periodic and split over 3 boxes (the window holds the images), layers
// on x and z. The passes alone, without MPI: mpi_identity runs the exchange.
TEMPLATE_LIST_TEST_CASE("a rank's PML window gives its box one process's corrections",
                        "[boundary][pml][parallel]", test::ExecSpaces) {
  using Space = TestType;
  using Field = typename PmlPasses<double, Space>::Field;
  struct Case {
    std::array<int, 3> ranks;
    std::array<bool, 3> periodic;
    bool surface;
    std::array<int, 6> T;
  };
  const std::array<int, 3> global{24, 24, 16};
  const SiteMedium whole = uniform_site_medium(isotropic(3000, 1730, 2000), 5.0, global);
  const FccLayout &G = whole.layout;
  for (const Case &k : {Case{{2, 2, 1}, {false, false, false}, true, {4, 4, 4, 4, 0, 4}},
                        Case{{1, 3, 1}, {false, true, false}, false, {4, 4, 0, 0, 4, 4}},
                        Case{{1, 6, 1}, {false, false, false}, true, {4, 4, 4, 4, 0, 4}}}) {
    PmlProfile prof;
    prof.thickness = k.T;
    prof.d0 = PmlProfile::damping_for(1e-3, 3000, 4, 5.0);
    prof.alpha_max = M_PI * 15;
    prof.multiaxial = 0.05;
    prof.periodic = k.periodic;
    prof.free_surface = k.surface;
    const double dt = 5e-4;
    // Two displacements over the grid (seeds 1, 2); the halo holds walls.
    std::vector<std::array<std::vector<double>, 3>> u(2);
    for (int q = 0; q < 2; ++q) {
      std::mt19937 gen(1 + q);
      std::normal_distribution<double> nd;
      for (auto &c : u[q]) {
        c.assign(G.padded_size(), 0.0);
        for (int i = 0; i < G.nx; ++i)
          for (int j = 0; j < G.ny; ++j)
            for (int m = 1; m <= G.nz / 2; ++m)
              c[G.index(i, j, m)] = nd(gen);
      }
    }
    // u on layout L, whose point 0 is the grid's `origin` (periodic images,
    // walls). Along an axis in `bare`, L's halo rows stay zero: a window
    // holds u only kPmlReach beyond its box, as the engine's exchange fills it.
    auto on = [&](const FccLayout &L, const std::array<int, 3> &o, const std::vector<double> &c,
                  const std::array<bool, 2> &bare) {
      Field f("u", L.padded_size());
      auto h = Kokkos::create_mirror_view(f);
      for (int i = -2; i < L.nx + 2; ++i)
        for (int j = -2; j < L.ny + 2; ++j) {
          int g[2] = {o[0] + i, o[1] + j};
          const int n[2] = {L.nx, L.ny}, at[2] = {i, j};
          bool inside = true;
          for (int a = 0; a < 2; ++a) {
            if (k.periodic[a])
              g[a] = ((g[a] % global[a]) + global[a]) % global[a];
            inside = inside && g[a] >= 0 && g[a] < global[a];
            inside = inside && !(bare[a] && (at[a] < 0 || at[a] >= n[a]));
          }
          for (int m = 0; m < L.nzh; ++m)
            h(L.index(i, j, m)) = inside ? c[G.index(g[0], g[1], m)] : 0.0;
        }
      Kokkos::deep_copy(f, h);
      return f;
    };
    // The corrections of two steps on layout L from tables t (u on layout U at origin uo).
    auto corrections = [&](PmlTables<double> t, const FccLayout &U, const std::array<int, 3> &uo,
                           const FccLayout &L, const std::array<bool, 2> &bare) {
      PmlPasses<double, Space> passes(std::move(t));
      std::vector<std::vector<double>> out;
      for (int q = 0; q < 2; ++q) {
        Field uf[3], next[3];
        for (int c = 0; c < 3; ++c) {
          uf[c] = on(U, uo, u[q][c], bare);
          next[c] = Field("next", L.padded_size());
        }
        passes.apply(uf, next);
        for (int c = 0; c < 3; ++c) {
          auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), next[c]);
          out.emplace_back(h.data(), h.data() + h.extent(0));
        }
      }
      return out;
    };
    const auto one =
        corrections(build_pml<double>(whole, dt, prof), G, {0, 0, 0}, G, {false, false});
    double scale = 0;
    for (const auto &f : one)
      for (double x : f)
        scale = std::max(scale, std::abs(x));
    REQUIRE(scale > 0);
    const Decomposition d = plan_decomposition(global, k.ranks[0] * k.ranks[1], k.ranks);
    double worst = 0;
    long compared = 0, nonzero = 0;
    for (int r = 0; r < d.ranks(); ++r) {
      const Box own = box_of(d, d.coords_of(r)), win = PmlWindow::widen(own, global);
      PmlProfile p = prof;
      p.window = PmlWindow{global, own, win};
      const FccLayout O(own.points[0], own.points[1], own.points[2]),
          W(win.points[0], win.points[1], win.points[2]);
      const auto mine =
          corrections(build_pml<double>(slice_site_medium(whole, win, k.periodic), dt, p), W,
                      win.origin, O, {p.window->split(0), p.window->split(1)});
      for (std::size_t f = 0; f < mine.size(); ++f)
        for (int i = 0; i < O.nx; ++i)
          for (int j = 0; j < O.ny; ++j)
            for (int m = 1; m <= O.nz / 2; ++m) {
              const double a = mine[f][O.index(i, j, m)],
                           b = one[f][G.index(own.origin[0] + i, own.origin[1] + j, m)];
              worst = std::max(worst, std::abs(a - b));
              ++compared;
              nonzero += b != 0;
            }
    }
    INFO("ranks " << k.ranks[0] << " x " << k.ranks[1] << ": " << compared << " values, " << nonzero
                  << " corrected; largest difference " << worst << " of " << scale);
    CHECK(nonzero > 1000);
    CHECK(worst == 0.0);
  }
}
