// The PML's long stability runs (perf/run_pml_decay.sh; perf/RESULTS.md's
// stability entries for the stretched-spring and positive-form PML): a
// uniform n^3 box (a = 5 m) with T-site layers on its faces (edges and
// corners too), a smooth random pulse at rest, no source
// (tests/pml_decay.hpp, what tests/test_pml.cpp runs for 2000 steps). Per
// medium, the interior kinetic energy's peak and its largest values per
// quarter, and the strict check: the second half under 1e-6 of the peak
// (absorbed) and the last quarter under the third (still falling).
//   dlm_pml_decay [--variant V] [--media M] [--box n,T] [--steps N] [--faces F]
//                 [--surface] [--trace]
//     --variant V  the layer, e.g. "alpha=0.1,sponge=1,smpml=1" (perf/pml_variant.hpp);
//                  "pml=0" runs the sponge (strength 15) instead
//     --media M    which of the five media (tests/pml_layer.hpp), e.g. "01": 0 isotropic,
//                  1 Igel (Voigt order), 2 Igel (paper order), 3 VTI tilted 30, 4 VTI 60;
//                  default all
//     --box n,T    points per axis and layer sites, default 20,5
//     --steps N    default 2000, at least 800 (issue 14 asks 100 000)
//     --faces F    e.g. "110000": which faces take a layer (x-, x+, y-, y+, z-, z+; an axis
//                  without either is periodic); default all
//     --surface    a free surface instead of the z- layer
//     --trace      prints the interior energy every 200 steps
#include "pml_decay.hpp"
#include "pml_variant.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

using namespace dlm;
using namespace dlm::test;

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string variant, media, faces;
  int n = 20, T = 5, steps = 2000;
  bool surface = false, trace = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--surface") {
        surface = true;
        continue;
      }
      if (arg == "--trace") {
        trace = true;
        continue;
      }
      if (i + 1 >= argc)
        throw std::invalid_argument(arg + " wants a value");
      const std::string value = argv[++i];
      if (arg == "--variant")
        variant = value;
      else if (arg == "--media")
        media = value;
      else if (arg == "--box") {
        if (std::sscanf(value.c_str(), "%d,%d", &n, &T) != 2)
          throw std::invalid_argument("--box wants n,T, e.g. 40,12");
      } else if (arg == "--steps")
        steps = std::stoi(value);
      else if (arg == "--faces") {
        if (value.size() != 6 || value.find_first_not_of("01") != std::string::npos)
          throw std::invalid_argument("--faces wants six 0s and 1s, e.g. 110000");
        faces = value;
      } else
        throw std::invalid_argument("unknown argument " + arg);
    }
    // The energy is sampled every 200 steps: each quarter needs a sample.
    if (steps < 800 || n < 2 * T + 2)
      throw std::invalid_argument("--steps at least 800 and --box n at least 2 T + 2");
    const Layer lay = perf::parse_variant(variant);
    std::printf("box %d^3, %d-site layers%s, %d steps, variant \"%s\"%s\n", n, T,
                surface ? " under a free surface" : "", steps, variant.c_str(),
                faces.empty() ? "" : (", faces " + faces).c_str());
    int index = -1;
    for (const Medium &med : layer_media()) {
      ++index;
      if (!media.empty() && media.find(std::to_string(index)) == std::string::npos)
        continue;
      const StabilityMedium M = stability_medium(med, n);
      const InteriorEnergy e =
          interior_energy_of(M, steps, n, T, surface, false, lay, faces, trace);
      const bool absorbed = e.late < 1e-6 * e.peak, falling = e.last < e.third;
      std::printf("%s: interior kinetic energy, peak %.4e, largest in the second quarter %.4e, "
                  "in the second half %.4e, in the third quarter %.4e, in the last quarter "
                  "%.4e: %s, %s\n",
                  M.label.c_str(), e.peak, e.second, e.late, e.third, e.last,
                  absorbed ? "absorbed" : "NOT absorbed",
                  falling ? "still falling" : "NOT falling");
      std::fflush(stdout);
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "dlm_pml_decay: %s\n", e.what());
    return 2;
  }
  return 0;
}
