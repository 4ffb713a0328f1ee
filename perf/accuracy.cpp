// dlm_accuracy: misfit against the Stokes solution (Aki & Richards 4.23) for a
// point force in an isotropic medium, at several spacings, float and double,
// with the wall time of the time stepping: the data for the speed-accuracy
// chart in perf/RESULTS.md.
//   dlm_accuracy [--f0 20] [--spacings 10,5,2.5] [--csv FILE]
// The geometry scales with the S wavelength (receivers 1.5 wavelengths away),
// so only points per wavelength = vs / (f0 a) matter for the misfit.
#include "dlm/verify.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<double> spacings{10, 5, 2.5};
  double f0 = 20.0;
  std::string csv;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--spacings") {
      spacings.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ','))
        spacings.push_back(std::stod(tok));
    } else if (a == "--f0") {
      f0 = std::stod(argv[++i]);
    } else if (a == "--csv") {
      csv = argv[++i];
    }
  }
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "medium,scalar,ppw,spacing_m,f0_hz,points,steps,wall_s,per_step_s,misfit,"
           "predicted_qs_phase_error,predicted_qp_phase_error\n";
  }
  const Medium iso = isotropic(3000, 1700, 2400);
  for (double a : spacings) {
    StokesCase c;
    c.spacing = a;
    c.ppw = c.vs / (f0 * a);
    const double ppw = c.ppw;
    // Lattice theory beside the measurement: mean phase-velocity error at
    // this many points per S wavelength (qS) and per P wavelength (qP: 1.76x more).
    const StiffnessInversion inv(c.spacing);
    const auto coef = inv.solve(iso);
    const double qs = phase_error(iso, inv, coef, ppw, 400).mean[0];
    const double qp = phase_error(iso, inv, coef, ppw * c.vp / c.vs, 400).mean[2];
    for (int prec = 0; prec < 2; ++prec) {
      const StokesResult r = prec ? stokes_misfit<double, Kokkos::DefaultExecutionSpace>(c)
                                  : stokes_misfit<float, Kokkos::DefaultExecutionSpace>(c);
      std::printf("isotropic %-6s ppw %5.1f a %.1f m f0 %.2f Hz n %d steps %ld wall %.2f s "
                  "(%.4f s/step) misfit %.4f | predicted qS %.3f %%, qP %.3f %%\n",
                  prec ? "double" : "float", ppw, c.spacing, r.f0, r.points, r.steps, r.wall_s,
                  r.per_step_s, r.misfit, 100 * qs, 100 * qp);
      std::fflush(stdout);
      if (out)
        out << "isotropic," << (prec ? "double" : "float") << "," << ppw << "," << c.spacing << ","
            << r.f0 << "," << r.points << "," << r.steps << "," << r.wall_s << "," << r.per_step_s
            << "," << r.misfit << "," << qs << "," << qp << "\n";
    }
  }
  return 0;
}
