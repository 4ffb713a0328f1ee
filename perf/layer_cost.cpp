// What an absorbing layer's site costs against an interior site, in one
// pass (perf/run_layer_cost.sh): a uniform isotropic box of n^3 points
// (vp 3000, vs 1730, rho 2000, a = 5 m, float) stepped with
//   periodic  no layers, every axis periodic (the interior's cost),
//   sponge    T-site sponge on every face,
//   positive  the positive-form PML (engine/perfectly_matched.hpp),
//   octahedral the octahedral PML (engine/octahedral_pml.hpp), separable,
//   octahedral-multi  the same, multi-axial (every box damps every axis: at
//             the ratio the engine chooses for an anisotropic medium, at 0.1
//             over the isotropic one),
// for each kernel family (host rows, portable). A layer site's cost in
// interior sites is 1 + (t - t_periodic) / t_periodic x sites / layer sites
// (the layer sites: those within T of a face).
//   dlm_layer_cost [n] [T] [steps] [layers, e.g. periodic,octahedral] [faces, e.g. 110000]
//                  [families: host, portable or both] [medium: iso or vti60]
// (vti60: Thomsen VTI vp0 3000, vs0 1500, rho 2200, eps 0.2, delta 0.1,
// gamma 0.15, tilted by 60 degrees at azimuth 20: its layers read every
// coefficient, the isotropic medium's only the orthotropic ones)
// (faces: which of x-, x+, y-, y+, z-, z+ take a layer; the other axes periodic).
// cpu_seconds is the process's CPU time: on one thread, a time that a busy
// host's time slicing does not inflate.
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/scene/absorbing.hpp"

#include <Kokkos_Core.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

using namespace dlm;

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  const int n = argc > 1 ? std::atoi(argv[1]) : 62, T = argc > 2 ? std::atoi(argv[2]) : 12,
            steps = argc > 3 ? std::atoi(argv[3]) : 100;
  const std::string only = argc > 4 ? std::string(",") + argv[4] + "," : "";
  const std::string faces = argc > 5 ? argv[5] : "111111";
  const std::string families = argc > 6 ? argv[6] : "both";
  const double a = 5.0;
  const std::string medium = argc > 7 ? argv[7] : "iso";
  const bool vti = medium == "vti60";
  if (!vti && medium != "iso") {
    std::fprintf(stderr, "dlm_layer_cost: unknown medium %s (iso or vti60)\n", medium.c_str());
    return 2;
  }
  const Medium med =
      vti ? vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 60, 20) : isotropic(3000, 1730, 2000);
  const StiffnessInversion inv(a);
  const double dt = 0.5 * certify(med, inv, inv.solve(med)).dt_max;
  const SiteMedium sites = uniform_site_medium(med, a, {n, n, n});
  double inner = 0.5;
  for (int a = 0; a < 3; ++a)
    inner *= n - T * ((faces[2 * a] == '1') + (faces[2 * a + 1] == '1'));
  const double all = double(n) * n * n / 2;
  std::printf("# %d^3 points, %d-site layers on faces %s (%.1f %% of the sites), %d steps, "
              "float, %s x %d\n",
              n, T, faces.c_str(), 100 * (all - inner) / all, steps,
              Kokkos::DefaultExecutionSpace::name(), Kokkos::DefaultExecutionSpace().concurrency());
  std::printf("family,layer,seconds,M_updates_per_s,layer_site_in_interior_sites,cpu_seconds\n");
  for (KernelFamily fam : {KernelFamily::Host, KernelFamily::Portable}) {
    if (families != "both" && families != to_string(fam))
      continue;
    double t_periodic = 0;
    for (const std::string layer :
         {"periodic", "sponge", "positive", "octahedral", "octahedral-multi"}) {
      if (!only.empty() && only.find("," + layer + ",") == std::string::npos)
        continue;
      EngineOptions opt;
      opt.dt = dt;
      opt.kernel = fam;
      if (layer == "periodic") {
        opt.grid.periodic = {true, true, true};
      } else {
        for (int f = 0; f < 6; ++f) {
          opt.absorber.thickness[f] = faces[f] == '1' ? T : 0;
          opt.grid.periodic[f / 2] = faces[2 * (f / 2)] != '1' && faces[2 * (f / 2) + 1] != '1';
        }
        if (layer == "sponge") {
          opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, T, 3000, a);
        } else {
          opt.absorber.use_pml(T, 1e-3, 3000, a, 20);
          opt.absorber.pml.form =
              layer == "positive" ? PmlForm::PositiveSprings : PmlForm::Octahedral;
          opt.absorber.pml.multiaxial = layer == "positive" ? PmlOptions{}.multiaxial : 0.0;
          opt.absorber.pml.anisotropic = true; // the cost, not the layer's stability
          if (layer == "octahedral-multi")
            opt.absorber.pml.multiaxial = vti ? kMultiaxialFromMedium : 0.1;
        }
      }
      Engine<float, Kokkos::DefaultExecutionSpace> eng(sites, opt);
      for (int s = 0; s < 5; ++s) // warm up
        eng.step();
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      for (int s = 0; s < steps; ++s)
        eng.step();
      Kokkos::fence();
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
      if (layer == "periodic")
        t_periodic = sec;
      const double cost = 1 + (sec - t_periodic) / t_periodic * all / (all - inner);
      std::printf("%s,%s,%.3f,%.1f,%.2f,%.3f\n", to_string(fam), layer.c_str(), sec,
                  all * steps / sec / 1e6, layer == "periodic" ? 1.0 : cost, cpu);
      std::fflush(stdout);
    }
  }
}
