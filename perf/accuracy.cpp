// dlm_accuracy: the data for the speed-accuracy chart in perf/RESULTS.md, at
// several spacings, float and double, with the wall time of the time stepping:
//   isotropic: a point force against the Stokes solution (A&R 4.23); the
//     geometry scales with the S wavelength (receivers 1.5 wavelengths away);
//   igel: a spread force in the paper's triclinic medium on a periodic box
//     against the exact continuum mode sum of the same box (fixed geometry).
//   dlm_accuracy [--f0 20] [--spacings 10,5,2.5] [--igel-spacings LIST]
//                [--media isotropic,igel] [--csv FILE]
// With --absorbers (e.g. sponge:30,sponge:60,pml:12), instead: the
// isotropic series in float with the domain sized as a user would (the
// receivers' box plus --margin sites, default 4, then the layers, whose
// echoes count), once per absorber and spacing, interleaved so that each
// spacing's runs share one stretch of the machine; --csv takes
// absorber,thickness,ppw,spacing_m,points,steps,wall_s,per_step_s,misfit.
#include "dlm/verify/verify.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

// The Stokes series with the domain sized as a user would, per absorber.
static int user_sized_series(const std::vector<double> &spacings, double f0,
                             const std::string &list, int margin, const std::string &csv) {
  struct Layer {
    std::string name;
    int thickness;
  };
  std::vector<Layer> layers;
  std::stringstream ss(list);
  for (std::string tok; std::getline(ss, tok, ',');) {
    const auto colon = tok.find(':');
    if (colon == std::string::npos ||
        (tok.substr(0, colon) != "sponge" && tok.substr(0, colon) != "pml")) {
      std::fprintf(stderr, "dlm_accuracy: --absorbers: \"%s\"; allowed: sponge:T or pml:T\n",
                   tok.c_str());
      return 2;
    }
    layers.push_back({tok.substr(0, colon), std::stoi(tok.substr(colon + 1))});
  }
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "absorber,thickness,ppw,spacing_m,points,steps,wall_s,per_step_s,misfit\n";
  }
  for (double a : spacings)
    for (const Layer &l : layers) {
      StokesCase c;
      c.spacing = a;
      c.ppw = c.vs / (f0 * a);
      c.margin = margin;
      c.absorbing = l.thickness;
      c.pml = l.name == "pml";
      const StokesResult r = stokes_misfit<float, Kokkos::DefaultExecutionSpace>(c);
      std::printf("%-6s %2d sites  ppw %5.1f a %.2f m n %d steps %ld wall %.2f s (%.4f s/step) "
                  "misfit %.4f\n",
                  l.name.c_str(), l.thickness, c.ppw, a, r.points, r.steps, r.wall_s, r.per_step_s,
                  r.misfit);
      std::fflush(stdout);
      if (out)
        out << l.name << "," << l.thickness << "," << c.ppw << "," << a << "," << r.points << ","
            << r.steps << "," << r.wall_s << "," << r.per_step_s << "," << r.misfit << "\n";
    }
  return 0;
}

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<double> spacings{10, 5, 2.5}, igel_spacings;
  double f0 = 20.0;
  std::string csv, media = "isotropic,igel", absorbers;
  int margin = 4;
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
    } else if (a == "--igel-spacings") {
      igel_spacings.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ','))
        igel_spacings.push_back(std::stod(tok));
    } else if (a == "--media") {
      media = argv[++i];
    } else if (a == "--csv") {
      csv = argv[++i];
    } else if (a == "--absorbers") {
      absorbers = argv[++i];
    } else if (a == "--margin") {
      margin = std::stoi(argv[++i]);
    }
  }
  if (!absorbers.empty())
    return user_sized_series(spacings, f0, absorbers, margin, csv);
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "medium,scalar,ppw,spacing_m,f0_hz,points,steps,wall_s,per_step_s,misfit,"
           "predicted_qs_phase_error,predicted_qp_phase_error\n";
  }
  const Medium iso = isotropic(3000, 1700, 2400);
  for (double a : spacings) {
    if (media.find("isotropic") == std::string::npos)
      break;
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
  // The Igel medium (vp 3000 on C33, rho 2400): points per wavelength of the
  // slowest qS direction (729 m/s); the mean qS2 speed is 1733 m/s.
  const Medium igel = igel1995(3000, 2400, VoigtOrder::Standard);
  if (igel_spacings.empty())
    igel_spacings = spacings;
  for (double a : igel_spacings) {
    if (media.find("igel") == std::string::npos)
      break;
    ContinuumCase c;
    c.medium = igel;
    c.f0 = f0;
    c.spacing = a;
    const double ppw = min_qs_velocity(igel) / (f0 * a);
    const StiffnessInversion inv(a);
    const auto coef = inv.solve(igel);
    // Lattice theory at f0: each wave type at its own mean wavelength.
    double vmean[3] = {0, 0, 0};
    const auto dirs = sphere_directions(2000);
    for (const Vec3 &d : dirs)
      for (int q = 0; q < 3; ++q)
        vmean[q] += christoffel_velocities(igel, d)[q] / dirs.size();
    const double qs = phase_error(igel, inv, coef, vmean[0] / (f0 * a), 400).mean[0];
    const double qp = phase_error(igel, inv, coef, vmean[2] / (f0 * a), 400).mean[2];
    for (int prec = 0; prec < 2; ++prec) {
      const ContinuumResult r = prec ? continuum_misfit<double, Kokkos::DefaultExecutionSpace>(c)
                                     : continuum_misfit<float, Kokkos::DefaultExecutionSpace>(c);
      std::printf("igel      %-6s ppw %5.1f a %.2f m f0 %.2f Hz n %d steps %ld wall %.2f s "
                  "(%.4f s/step) misfit %.4f [reference %ld modes, %.1f s] | predicted qS2 "
                  "%.3f %%, qP %.3f %%\n",
                  prec ? "double" : "float", ppw, a, f0, r.points, r.steps, r.wall_s, r.per_step_s,
                  r.misfit, r.modes, r.reference_s, 100 * qs, 100 * qp);
      std::fflush(stdout);
      if (out)
        out << "igel," << (prec ? "double" : "float") << "," << ppw << "," << a << "," << f0 << ","
            << r.points << "," << r.steps << "," << r.wall_s << "," << r.per_step_s << ","
            << r.misfit << "," << qs << "," << qp << "\n";
    }
  }
  return 0;
}
