// Which media make the octahedral PML grow, and the least multi-axial ratio
// that holds them, from the lattice's own symbol (issue 33 point 3;
// lattice/octahedral_form.hpp, matched_layer_stability): per axis, the worst
// E_a / (2 m omega^2) over the zone (< 0: a layer on that axis grows unaided)
// and the ratio each axis needs. Seconds per medium.
//   dlm_pml_criterion [grid]
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

using namespace dlm;

int main(int argc, char **argv) {
  const int N = argc > 1 ? std::atoi(argv[1]) : 32;
  const double a = 5.0;
  const StiffnessInversion inv(a);
  const SpringSet set(a);
  const std::vector<std::pair<std::string, Medium>> media = {
      {"iso", isotropic(3000, 1730, 2000)},
      {"igel", igel1995(3000, 2000, VoigtOrder::Standard)},
      {"igel-paper", igel1995(3000, 2000, VoigtOrder::Paper)},
      {"vti0", vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 0, 20)},
      {"vti30", vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30, 20)},
      {"vti60", vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 60, 20)}};
  std::printf("# grid %d^3 over [-pi, pi)^3 (lattice units)\n", N);
  std::printf("%-11s %10s %10s %10s %8s %8s %8s %8s %8s %8s %8s  %s\n", "medium", "worst x",
              "worst y", "worst z", "need x", "need y", "need z", "most x", "most y", "most z",
              "seconds", "worst at k");
  for (const auto &[name, med] : media) {
    const auto t0 = std::chrono::steady_clock::now();
    const MatchedLayerStability s =
        matched_layer_stability(octahedral_form(build_stencil(set, inv.solve(med))), N);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%-11s %10.3e %10.3e %10.3e %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %8.2f  (%.2f %.2f "
                "%.2f)\n",
                name.c_str(), s.worst[0], s.worst[1], s.worst[2], s.need[0], s.need[1], s.need[2],
                s.most[0], s.most[1], s.most[2], sec, s.worst_k[0], s.worst_k[1], s.worst_k[2]);
  }
}
