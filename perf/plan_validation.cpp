// dlm_plan_validation: the accuracy planner's predicted misfit against the
// measured one, on verification runs that were not used to build or tune it
// (the planner has no fitted parameter): isotropic point forces against
// Stokes, the Igel and a tilted VTI medium on a periodic box against the
// exact continuum, at several spacings, frequencies and distances.
//   dlm_plan_validation [--cases LIST] [--csv FILE] [--scalar double|float]
// LIST: comma-separated case names (default: all, see kCases).
#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/verify/verify.hpp"

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

namespace {

struct Case {
  std::string name;
  std::string kind;            // "stokes" or "continuum"
  double vp = 3000, vs = 1700; // stokes
  double ppw = 10, wavelengths = 1.5, spacing = 10;
  std::string medium; // continuum: "igel" or "vti30"
  double f0 = 20, offset = 110;
  // The periodic box (m): at 320 m the source's periodic images arrived
  // within the window, which the planner (free space) does not model; at
  // 480 m and 640 m igel-f15-a5 measures the same 0.1365 (0.2056 at 320 m).
  double box = 480;
};

const std::vector<Case> kCases = {
    {"iso-ppw6-L1.5", "stokes", 3000, 1700, 6, 1.5, 10, ""},
    {"iso-ppw8-L3", "stokes", 3000, 1700, 8, 3, 10, ""},
    {"iso-ppw12-L2", "stokes", 3000, 1700, 12, 2, 10, ""},
    {"iso-ppw16-L1", "stokes", 3000, 1700, 16, 1, 10, ""},
    {"iso-nu0.4-ppw10-L2", "stokes", 3000, 1224.7, 10, 2, 10, ""},
    {"igel-f15-a5", "continuum", 0, 0, 0, 0, 5, "igel", 15, 110},
    {"igel-f25-a4-R130", "continuum", 0, 0, 0, 0, 4, "igel", 25, 130},
    {"igel-f30-a2.5-R90", "continuum", 0, 0, 0, 0, 2.5, "igel", 30, 90},
    {"vti30-f20-a5", "continuum", 0, 0, 0, 0, 5, "vti30", 20, 110},
    {"vti30-f30-a4-R140", "continuum", 0, 0, 0, 0, 4, "vti30", 30, 140},
    {"vti30-f20-a8", "continuum", 0, 0, 0, 0, 8, "vti30", 20, 110},
    {"vti30-f40-a2.5-R100", "continuum", 0, 0, 0, 0, 2.5, "vti30", 40, 100},
};

// A scene of one homogeneous medium, one force and receivers at site offsets:
// what the planner sees of the verification run.
Scene scene_of(const Medium &m, double a, double f0, const Vec3 &force,
               const std::vector<std::array<int, 3>> &offsets) {
  Scene s;
  s.grid.spacing = a;
  s.grid.points = {1000, 1000, 1000};
  s.time.duration = 1;
  RegionSpec r;
  r.medium = m;
  s.regions.push_back(r);
  SourceSpec src;
  src.direction = {force[0], force[1], force[2]};
  src.f0 = f0;
  src.t0 = 1.2 / f0;
  s.sources.push_back(src);
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    ReceiverSpec rec;
    rec.name = "r" + std::to_string(i);
    rec.position = {offsets[i][0] * a, offsets[i][1] * a, offsets[i][2] * a};
    s.receivers.push_back(rec);
  }
  return s;
}

} // namespace

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::string csv, only, scalar = "double";
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv")
      csv = argv[++i];
    else if (a == "--cases")
      only = argv[++i];
    else if (a == "--scalar")
      scalar = argv[++i];
  }
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "case,reference,medium,spacing_m,f0_hz,distance_m,ppw_fmax,receiver,direction,"
           "measured,predicted,ratio,wall_s\n";
  }
  for (const Case &c : kCases) {
    if (!only.empty() && ("," + only + ",").find("," + c.name + ",") == std::string::npos)
      continue;
    Medium m;
    std::vector<double> measured, energy;
    std::vector<std::array<int, 3>> offs;
    Vec3 force = Vec3::UnitZ();
    double a = c.spacing, f0 = c.f0, wall = 0, total = 0, dt = 0;
    if (c.kind == "stokes") {
      StokesCase sc;
      sc.vp = c.vp;
      sc.vs = c.vs;
      sc.ppw = c.ppw;
      sc.spacing = c.spacing;
      sc.offset_wavelengths = c.wavelengths;
      m = isotropic(c.vp, c.vs, sc.rho);
      const StokesResult r = scalar == "float"
                                 ? stokes_misfit<float, Kokkos::DefaultExecutionSpace>(sc)
                                 : stokes_misfit<double, Kokkos::DefaultExecutionSpace>(sc);
      measured = r.receiver_misfit;
      energy = r.receiver_energy;
      offs = r.receiver_offset;
      f0 = r.f0;
      dt = r.dt;
      wall = r.wall_s;
      total = r.misfit;
    } else {
      ContinuumCase cc;
      cc.medium = c.medium == "igel" ? igel1995(3000, 2400, VoigtOrder::Standard)
                                     : vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30.0);
      cc.f0 = c.f0;
      cc.spacing = c.spacing;
      cc.offset = c.offset;
      cc.box = c.box;
      m = cc.medium;
      const ContinuumResult r = scalar == "float"
                                    ? continuum_misfit<float, Kokkos::DefaultExecutionSpace>(cc)
                                    : continuum_misfit<double, Kokkos::DefaultExecutionSpace>(cc);
      measured = r.receiver_misfit;
      energy = r.receiver_energy;
      offs = r.receiver_offset;
      force = r.force;
      dt = r.dt;
      wall = r.wall_s;
      total = r.misfit;
    }
    const Scene s = scene_of(m, a, f0, force, offs);
    const PlanMedia media(s);
    const double width = c.kind == "continuum" ? ContinuumCase{}.sigma : 0.0;
    // At the run's own dt (the verify library's dt_fraction, not the scenes' plan).
    const AccuracyPlan plan = plan_accuracy(media, a, dt, {}, width);
    // The run's misfit weighs receivers by the reference's energy: the prediction likewise.
    double pn = 0, pd = 0;
    for (std::size_t i = 0; i < offs.size(); ++i) {
      const double p = plan.receivers[i].predicted_misfit;
      pn += p * p * energy[i];
      pd += energy[i];
      const Vec3 d = Vec3(offs[i][0], offs[i][1], offs[i][2]).normalized();
      std::printf("%-22s r%zu [%+.2f %+.2f %+.2f] R %6.1f m ppw(fmax) %5.2f: measured %.4f "
                  "predicted %.4f ratio %.2f\n",
                  c.name.c_str(), i, d[0], d[1], d[2], plan.receivers[i].distance_m,
                  plan.receivers[i].points_per_wavelength, measured[i], p, p / measured[i]);
      if (out)
        out << c.name << "," << (c.kind == "stokes" ? "Stokes" : "continuum") << ","
            << (c.kind == "stokes" ? "isotropic vp/vs " + std::to_string(c.vp / c.vs).substr(0, 4)
                                   : c.medium)
            << "," << a << "," << f0 << "," << plan.receivers[i].distance_m << ","
            << plan.receivers[i].points_per_wavelength << ",r" << i << ",\"" << d[0] << " " << d[1]
            << " " << d[2] << "\"," << measured[i] << "," << p << "," << p / measured[i] << ","
            << wall << "\n";
    }
    const double ptot = std::sqrt(pn / pd);
    std::printf("%-22s ALL a %.2f m f0 %.2f Hz: measured %.4f predicted %.4f ratio %.2f "
                "(lattice %.1f s)\n",
                c.name.c_str(), a, f0, total, ptot, ptot / total, wall);
    std::fflush(stdout);
    if (out)
      out << c.name << "," << (c.kind == "stokes" ? "Stokes" : "continuum") << ",all," << a << ","
          << f0 << ",," << plan.predicted_misfit << ",all,," << total << "," << ptot << ","
          << ptot / total << "," << wall << "\n";
  }
  return 0;
}
