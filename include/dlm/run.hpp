// A whole run from a scene: media on the sites, certificate, engine, sources,
// receivers, snapshots, output, progress. `dlm run SCENE` calls run_scene.
#pragma once

#include "dlm/engine.hpp"
#include "dlm/scene.hpp"

#include <iosfwd>
#include <stdexcept>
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
// A run stopped by SIGINT or SIGTERM after writing its checkpoint; the
// output stays .partial. `status` is the exit status: 130 (SIGINT), 143 (SIGTERM).
class Interrupted : public std::runtime_error {
public:
  Interrupted(const std::string &what, int status, long step, std::string checkpoint)
      : std::runtime_error(what), status(status), step(step), checkpoint(std::move(checkpoint)) {}
  int status;
  long step;
  std::string checkpoint;
};

// Throws InputError for bad scenes (and for a `restart` checkpoint that is
// missing or was written for another scene), std::runtime_error on blow-up,
// Interrupted on SIGINT / SIGTERM. `restart`: a checkpoint to continue from
// (empty: start at step 0). `stop_after_step` (tests): behave as if SIGTERM
// arrived once the step counter reaches it (negative: never).
RunResult run_scene(const Scene &scene, std::ostream &log, const std::string &restart = "",
                    long stop_after_step = -1);

} // namespace dlm
