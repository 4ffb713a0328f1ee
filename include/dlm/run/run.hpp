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

// The bytes a run's outputs take on disk, estimated before it steps (in the
// run's precision, with HDF5's per-dataset overhead): PREFIX.h5 (receivers,
// snapshots), the SEG-Y gathers, one checkpoint (two are on disk while the
// next replaces the last) and the reserve beside the output
// (io/disk_space.hpp). `absorber_values`: the PML's memory, in scalars.
struct OutputEstimate {
  double receivers = 0, snapshots = 0, hdf5_overhead = 0, segy = 0, checkpoint = 0, reserve = 0;
  double hdf5() const { return receivers + snapshots + hdf5_overhead; }
  double total() const { return hdf5() + segy + 2 * checkpoint + reserve; }
};
OutputEstimate estimate_output_bytes(const Scene &scene, double dt,
                                     std::size_t absorber_values = 0);
// An InputError naming output.folder, the bytes needed and the bytes free,
// when `need` exceeds the free space of the output folder's filesystem
// (less a PREFIX.h5.partial of an earlier run, which the run overwrites).
void check_output_space(const Scene &scene, const OutputEstimate &need);

// The run's stability limit: the certified dt_max, or for heterogeneous media
// the smaller assembled operator's Lanczos limit (logged). Refuses a time.dt
// above either. Collective with a subdomain. dlm run and dlm plan both give
// it to PlanMedia, whose plan_time_step chooses the dt under it, so the plan
// predicts the run's own dt.
StabilityLimit scene_dt_limit(const Scene &scene, const SceneMedium &sm, std::ostream &log);

} // namespace dlm
