// The scan that chose kDefaultAbsorbingStrength (perf/run_absorbing_strength.sh):
// the sponge's echo at normal incidence per layer thickness, strength and
// points per wavelength, against a reflection-free longer bar
// (tests/normal_incidence.hpp, what tests/test_boundary.cpp checks at the
// default). Columns: R (reference-subtracted peak echo over the incident
// peak), R_window (the same from time windows alone) and E_ratio (the echo's
// energy outside the layers over the initial energy).
//   dlm_absorbing_strength [--thickness T,...] [--strength S,...] [--ppw P,...]
//     defaults: thickness 10,15,20,25,30; strength 5,10,15,20,25,30,40,50,60,80;
//     ppw 5,10,20
#include "normal_incidence.hpp"
#include "number_list.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<double> thickness{10, 15, 20, 25, 30},
      strength{5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0}, ppws{5.0, 10.0, 20.0};
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc)
        throw std::invalid_argument(arg + " wants a value");
      const std::string value = argv[++i];
      if (arg == "--thickness")
        thickness = number_list(value);
      else if (arg == "--strength")
        strength = number_list(value);
      else if (arg == "--ppw")
        ppws = number_list(value);
      else
        throw std::invalid_argument("unknown argument " + arg);
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "dlm_absorbing_strength: %s\n", e.what());
    return 2;
  }
  std::printf("%9s %9s %5s %12s %12s %12s\n", "thickness", "strength", "ppw", "R", "R_window",
              "E_ratio");
  for (double T : thickness)
    for (double s : strength)
      for (double ppw : ppws) {
        const test::NormalReflection r =
            test::normal_incidence<Kokkos::DefaultHostExecutionSpace>(s, int(T), ppw);
        std::printf("%9d %9.1f %5.0f %12.3e %12.3e %12.3e\n", int(T), s, ppw, r.R, r.R_window,
                    r.energy_ratio);
        std::fflush(stdout);
      }
  return 0;
}
