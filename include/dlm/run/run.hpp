// A whole run from a scene: media on the sites, certificate, engine, sources,
// receivers, snapshots, output, progress. `dlm run SCENE` calls run_scene.
#pragma once

#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/scene/scene.hpp"

#include <iosfwd>
#include <stdexcept>
#include <string>

namespace dlm {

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

// A run stopped by its blow-up check; the output stays .partial. Every rank
// of a decomposed run throws it at the same step.
class RunStopped : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Throws InputError for bad scenes (and for a `restart` checkpoint that is
// missing or was written for another scene), RunStopped on blow-up,
// Interrupted on SIGINT / SIGTERM. `restart`: a checkpoint to continue from
// (empty: start at step 0). `stop_after_step` (tests): behave as if SIGTERM
// arrived once the step counter reaches it (negative: never).
RunResult run_scene(const Scene &scene, std::ostream &log, const std::string &restart = "",
                    long stop_after_step = -1);

struct SceneMedium;

// The run's stability limit: the certified dt_max, or for heterogeneous media
// the smaller assembled operator's Lanczos limit (logged). Refuses a time.dt
// above either. Collective with a subdomain. dlm run and dlm plan both give
// it to PlanMedia, whose plan_time_step chooses the dt under it, so the plan
// predicts the run's own dt.
StabilityLimit scene_dt_limit(const Scene &scene, const SceneMedium &sm, std::ostream &log);

} // namespace dlm
