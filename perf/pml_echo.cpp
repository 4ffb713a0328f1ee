// The absorbing layers' echo per incidence angle (perf/run_pml_echo.sh;
// perf/RESULTS.md's reflection tables): for each cell, a wave (P, SH, P-SV),
// a number of points per wavelength (5, 10, 20) and a layer (p: the PML of
// --variant, s: the sponge over its sites), the x+ layer's echo over the
// incident wave at each angle, against a reflection-free larger box
// (tests/pml_reflection.hpp, what tests/test_pml.cpp checks at a few cells).
// Ends with how many PML cells miss issue 14's target (0.3 % at 0-60
// degrees, 1 % beyond).
//   dlm_pml_echo [--medium K] [--variant V] [--cells C,...] [--angles A,...] [--trace R]
//     --medium K   one of the five media (tests/pml_layer.hpp): 0 isotropic (default),
//                  1 Igel (Voigt order), 2 Igel (paper order), 3 VTI tilted 30, 4 VTI 60
//     --variant V  the layer, e.g. "alpha=0.5,mpml=0" (perf/pml_variant.hpp; default the
//                  default test layer: the positive form, 12 sites, R 1e-3, alpha 1)
//     --cells C    e.g. "P10p,SH10s": wave, ppw, p(ml)|s(ponge); default all 18
//     --angles A   degrees, default 0,15,30,45,60,75
//     --trace R    prints receiver R's echo and incident amplitude every 10 steps
#include "number_list.hpp"
#include "pml_reflection.hpp"
#include "pml_variant.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;
using namespace dlm::test;

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::size_t medium = 0;
  std::string variant, cells;
  std::vector<double> angles{0, 15, 30, 45, 60, 75};
  int trace = -1;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc)
        throw std::invalid_argument(arg + " wants a value");
      const std::string value = argv[++i];
      if (arg == "--medium")
        medium = std::size_t(std::stoi(value));
      else if (arg == "--variant")
        variant = value;
      else if (arg == "--cells")
        cells = value;
      else if (arg == "--angles")
        angles = number_list(value);
      else if (arg == "--trace")
        trace = std::stoi(value);
      else
        throw std::invalid_argument("unknown argument " + arg);
    }
    const std::vector<Medium> media = layer_media();
    if (medium >= media.size())
      throw std::invalid_argument("--medium: 0 to " + std::to_string(media.size() - 1));
    if (angles.empty())
      throw std::invalid_argument("--angles: none given");
    const Medium &med = media[medium];
    const Layer base = perf::parse_variant(variant);
    int missed = 0, checked = 0;
    for (Wave w : {Wave::P, Wave::SH, Wave::PSV})
      for (double ppw : {5.0, 10.0, 20.0})
        for (int pml = 1; pml >= 0; --pml) {
          const std::string tag = wave_tag(w) + std::to_string(int(ppw)) + (pml ? "p" : "s");
          if (!cells.empty() && ("," + cells + ",").find("," + tag + ",") == std::string::npos)
            continue;
          Layer lay = base;
          lay.pml = pml;
          const auto r = reflection(med, w, ppw, lay, angles, trace);
          std::printf("%s: %-4s ppw %4.0f %-6s T=%d R %.0e n %.1f mpml %.2f alpha %.2f floor %.2f:",
                      med.label.c_str(), wave_tag(w), ppw, pml ? "pml" : "sponge", lay.thickness,
                      lay.R, lay.power, lay.multiaxial, lay.alpha, lay.alpha_floor);
          for (std::size_t k = 0; k < r.R.size(); ++k) {
            std::printf("  %2.0f: %.4f", r.angle[k], r.R[k]);
            if (pml) {
              ++checked;
              missed += !(r.R[k] < (r.angle[k] > 60 ? 0.01 : 0.003));
            }
          }
          std::printf("\n");
          std::fflush(stdout);
        }
    if (checked > 0)
      std::printf("issue 14's target (0.3 %% at 0-60 degrees, 1 %% beyond): missed at %d of %d "
                  "PML angles above\n",
                  missed, checked);
  } catch (const std::exception &e) {
    std::fprintf(stderr, "dlm_pml_echo: %s\n", e.what());
    return 2;
  }
  return 0;
}
