// dlm_side_by_side: issue 33's side-by-side problem, as the FD comparison ran
// it. Homogeneous isotropic whole space (vp 3000, vs 1730, rho 2000), a +z
// point force of 1e9 N at the origin with a 20 Hz Ricker (t0 0.06 s),
// receivers at (200, 0, 0) and (120, 120, 120) m, displacement 0-0.3 s,
// relative L2 misfit against Stokes (A&R 4.23) over both receivers; the
// interior [-100, 300] x [-100, 220]^2 m free of layers, the layers beyond it.
//   dlm_side_by_side [--spacings 5,4,3,2.5,2] [--layers LIST] [--csv FILE]
//                    [--dt-fraction F|planned]
// LIST: comma-separated kinds, each
//   none            no echo: 300 m more on every side (and a 30-site sponge),
//                   so that nothing reflected arrives within the window;
//   periodic        the interior alone, periodic, no layers: the cost baseline;
//   sponge:T, positive:T, octahedral:T   T sites of that layer (positive and
//                   octahedral: the two PML forms, engine/octahedral_pml.hpp);
//   default         what a scene with no [boundary] table gets
//                   (run/engine_options.hpp, scene_engine_options).
// Float, dt = F dt_max, or by default "planned": the dt a scene of this
// problem without time.dt gets (plan_time_step at accuracy.target's
// default); the default execution space.
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/scene/scene.hpp"
#include "dlm/scene/source.hpp"
#include "dlm/verify/reference.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

namespace {

constexpr double kVp = 3000, kVs = 1730, kRho = 2000, kF = 1e9, kF0 = 20, kT0 = 0.06, kEnd = 0.3;

struct Result {
  int points[3];
  long steps;
  double wall_s, misfit, dt_fraction;
  std::string absorber;
};

const std::vector<std::array<double, 3>> kReceivers{{200, 0, 0}, {120, 120, 120}};

// The scene a user would write for this problem at spacing h, its grid the
// interior plus `T` sites on every side (T < 0: the scene's own default).
std::string scene_text(double h, const std::array<int, 3> &n, const std::array<double, 3> &origin,
                       int thickness = -1) {
  std::ostringstream s;
  s.precision(17);
  s << "[grid]\nspacing = " << h << "\npoints = [" << n[0] << ", " << n[1] << ", " << n[2]
    << "]\norigin = [" << origin[0] << ", " << origin[1] << ", " << origin[2] << "]\n"
    << "[time]\nduration = " << kEnd << "\n[[medium]]\ntype = \"isotropic\"\nvp = " << kVp
    << "\nvs = " << kVs << "\nrho = " << kRho << "\n[[source]]\ntype = \"force\"\n"
    << "position = [0.0, 0.0, 0.0]\ndirection = [0.0, 0.0, 1.0]\namplitude = " << kF
    << "\nwavelet = \"ricker\"\nf0 = " << kF0 << "\nt0 = " << kT0 << "\n";
  for (const auto &x : kReceivers)
    s << "[[receiver]]\nposition = [" << x[0] << ", " << x[1] << ", " << x[2] << "]\n";
  if (thickness >= 0)
    s << "[boundary]\nthickness = " << thickness << "\n";
  return s.str();
}

// dt_fraction < 0: planned.
Result run(double h, const std::string &kind, double dt_fraction) {
  std::string name = kind;
  int T = 0;
  if (const auto c = kind.find(':'); c != std::string::npos) {
    name = kind.substr(0, c);
    T = std::stoi(kind.substr(c + 1));
  }
  const Medium med = isotropic(kVp, kVs, kRho);
  const StiffnessInversion inv(h);
  const double dt_max = certify(med, inv, inv.solve(med)).dt_max;
  // The interior in sites about the source (index 0), then the layers.
  const int lo = int(std::ceil(100 / h - 1e-9)), hx = int(std::ceil(300 / h - 1e-9)),
            hyz = int(std::ceil(220 / h - 1e-9));
  int extra = 0; // sites beyond the interior before the layer
  if (name == "none") {
    extra = int(std::ceil(300 / h));
    T = 30;
  }
  EngineOptions opt;
  // A scene of this problem, large enough for any default layer: its
  // default layers and its planned dt (at the receivers; the grid does not
  // enter the plan).
  const int big = lo + hx + 2 + 2000;
  const Scene probe = parse_scene(
      scene_text(h, {big, big, big}, {-(lo + 1000) * h, -(lo + 1000) * h, -(lo + 1000) * h}),
      "side by side");
  const double dt = dt_fraction < 0 ? plan_time_step(PlanMedia(probe), h, probe.accuracy.target).dt
                                    : dt_fraction * dt_max;
  if (name == "default") // what a scene without [boundary] gets
    T = probe.absorbing.thickness;
  int o = lo + extra + (name == "periodic" ? 0 : T); // the source's index on each axis
  o += (3 * o) % 2;                                  // a site: 3 o even
  std::array<int, 3> n{o + hx + 1 + extra + (name == "periodic" ? 0 : T),
                       o + hyz + 1 + extra + (name == "periodic" ? 0 : T), 0};
  n[2] = n[1];
  for (int &x : n)
    x += x % 2;
  const std::array<double, 3> origin{-o * h, -o * h, -o * h};
  const Scene scene = parse_scene(scene_text(h, n, origin,
                                             name == "default"    ? -1
                                             : name == "periodic" ? 0
                                                                  : T),
                                  "side by side");
  if (name == "default") {
    opt = scene_engine_options(scene, kVp, dt);
  } else {
    opt.dt = dt;
    if (name == "periodic") {
      opt.grid.periodic = {true, true, true};
    } else {
      opt.absorber.thickness = {T, T, T, T, T, T};
      if (name == "sponge" || name == "none") {
        opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, T, kVp, h);
      } else if (name == "positive" || name == "octahedral") {
        opt.absorber.use_pml(T, kDefaultPmlReflection, kVp, h, kF0);
        opt.absorber.pml.form = name == "positive" ? PmlForm::PositiveSprings : PmlForm::Octahedral;
        opt.absorber.pml.multiaxial = name == "positive" ? PmlOptions{}.multiaxial : 0.0;
      } else {
        throw std::invalid_argument("--layers: \"" + kind + "\"");
      }
    }
  }
  Engine<float, Kokkos::DefaultExecutionSpace> eng(uniform_site_medium(med, h, n), opt);
  std::vector<SiteForce> f;
  for (const auto &w : spread_weights({0, 0, 0}, h, n, origin))
    f.push_back({w.site, {0, 0, kF * w.w}});
  eng.add_source(f);
  const std::vector<std::array<double, 3>> &rx = kReceivers;
  std::vector<std::vector<SiteWeight>> rw;
  for (const auto &x : rx)
    rw.push_back(spread_weights(x, h, n, origin));
  const long steps = long(std::ceil(kEnd / dt));
  eng.set_receivers(rw, int(steps) + 1);
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 0; s <= steps; ++s) {
    eng.record(int(s));
    if (s < steps)
      eng.step({ricker(s * dt, kF0, kT0)});
  }
  Kokkos::fence();
  Result r{{n[0], n[1], n[2]},
           steps,
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
           0,
           dt / dt_max,
           eng.absorber()};
  if (!eng.absorber_note().empty())
    r.absorber += " (" + eng.absorber_note() + ")";
  const auto rec = eng.recorded();
  auto force = [&](double t) { return kF * ricker(t, kF0, kT0); };
  double num = 0, den = 0;
  for (std::size_t q = 0; q < rx.size(); ++q) {
    std::vector<std::array<double, 3>> ref(std::size_t(steps) + 1);
    double e[3] = {0, 0, 0};
    for (long s = 0; s <= steps; ++s) {
      ref[std::size_t(s)] = stokes_point_force(rx[q], {0, 0, 1}, kVp, kVs, kRho, force, s * dt);
      for (int c = 0; c < 3; ++c)
        e[c] += ref[std::size_t(s)][c] * ref[std::size_t(s)][c];
    }
    const double emax = std::max({e[0], e[1], e[2]});
    for (int c = 0; c < 3; ++c) {
      if (e[c] < 1e-6 * emax)
        continue; // vanishes by symmetry
      for (long s = 0; s <= steps; ++s) {
        const double d = rec(3 * q + c, s) - ref[std::size_t(s)][c];
        num += d * d;
        den += ref[std::size_t(s)][c] * ref[std::size_t(s)][c];
      }
    }
  }
  r.misfit = std::sqrt(num / den);
  return r;
}

} // namespace

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<double> spacings{5, 4, 3, 2.5, 2};
  std::vector<std::string> layers{"default", "octahedral:12", "sponge:30", "periodic"};
  std::string csv;
  double dt_fraction = -1; // planned
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    auto list = [&](const char *s) {
      std::vector<std::string> v;
      std::stringstream ss(s);
      for (std::string t; std::getline(ss, t, ',');)
        v.push_back(t);
      return v;
    };
    if (a == "--spacings") {
      spacings.clear();
      for (const auto &t : list(argv[++i]))
        spacings.push_back(std::stod(t));
    } else if (a == "--layers") {
      layers = list(argv[++i]);
    } else if (a == "--csv") {
      csv = argv[++i];
    } else if (a == "--dt-fraction") {
      const std::string f = argv[++i];
      dt_fraction = f == "planned" ? -1 : std::stod(f);
    }
  }
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "spacing_m,layers,nx,ny,nz,steps,wall_s,misfit,absorber,dt_fraction\n";
  }
  for (double h : spacings)
    for (const std::string &l : layers) {
      const Result r = run(h, l, dt_fraction);
      std::printf("h %.2f m %-14s %4d x %4d x %4d points dt %.3f dt_max %4ld steps %8.2f s misfit "
                  "%.4f (%s)\n",
                  h, l.c_str(), r.points[0], r.points[1], r.points[2], r.dt_fraction, r.steps,
                  r.wall_s, r.misfit, r.absorber.c_str());
      std::fflush(stdout);
      if (out)
        out << h << "," << l << "," << r.points[0] << "," << r.points[1] << "," << r.points[2]
            << "," << r.steps << "," << r.wall_s << "," << r.misfit << "," << r.absorber << ","
            << r.dt_fraction << "\n";
    }
}
