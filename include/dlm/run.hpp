// A whole run from a scene: media on the sites, certificate, engine, sources,
// receivers, snapshots, output, progress. `dlm run SCENE` calls run_scene.
#pragma once

#include "dlm/engine.hpp"
#include "dlm/scene.hpp"

#include <iosfwd>
#include <string>

namespace dlm {

// The medium of every site, the representation the scene needs, and the
// certified time-step limit over all distinct media.
struct SceneMedium {
  SiteMedium sites;
  double dt_max = 0.0;      // s, minimum over distinct media / sites
  double vp_max = 0.0;      // fastest qP velocity anywhere, m/s
  int distinct = 0;         // distinct media certified
  std::string summary;      // one line per distinct medium
};
SceneMedium build_scene_medium(const Scene &scene);

// Deterministic overthrust-like thrust-fold model: P velocity (m/s) at
// (x, y, z) in a box of size L, layered with depth, folded and thrust.
double thrust_fold_vp(double x, double y, double z, const std::array<double, 3> &L,
                      const std::array<double, 2> &vp_range);
// Gardner-type density (kg/m^3) for a P velocity in m/s.
inline double gardner_rho(double vp) { return 310.0 * std::pow(vp, 0.25); }

struct RunResult {
  std::string output; // final .h5 path
  long steps = 0;
  double wall_s = 0.0;
};
// Throws InputError for bad scenes, std::runtime_error on blow-up.
RunResult run_scene(const Scene &scene, std::ostream &log);

} // namespace dlm
