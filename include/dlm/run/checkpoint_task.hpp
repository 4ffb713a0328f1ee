// A run's checkpoints (io/checkpoint.hpp): written every
// output.checkpoint_every steps, every output.checkpoint_minutes of wall
// time and on a stop signal, and read back by a restart. A checkpoint holds
// the whole grid's state whatever the number of ranks, so a run restarts on
// any.
#pragma once

#include "dlm/engine/engine.hpp"
#include "dlm/io/checkpoint.hpp"
#include "dlm/run/energy_check.hpp"
#include "dlm/run/rank_box.hpp"
#include "dlm/run/receivers.hpp"
#include "dlm/run/snapshots.hpp"
#include "dlm/scene/scene.hpp"

#include <iosfwd>
#include <string>

namespace dlm {

struct SceneMedium;

// The numbers of a scene that a checkpoint must match to be continued, as
// "name=value;" items (output folder, prefix and checkpoint keys may change).
std::string scene_key(const Scene &scene, const SceneMedium &sm, double dt, long nsteps,
                      int scalar_bytes);
// The first item of two scene keys that differs, as "checkpoint X, scene Y".
std::string key_difference(const std::string &a, const std::string &b);

template <class Scalar, class Space> class CheckpointTask {
public:
  CheckpointTask(const Scene &scene, const SceneMedium &sm, const RankBox &box, double dt,
                 long nsteps, Engine<Scalar, Space> &eng, Receivers<Scalar, Space> &receivers,
                 Snapshots<Scalar, Space> &snapshots, EnergyCheck &energy);
  // PREFIX.checkpoint.h5 in the output folder.
  const std::string &path() const { return path_; }
  // After step `done`, `el` s into the run, `sig` the stop signal (0: none,
  // StopSignals::pending): writes a checkpoint when one is due, and logs
  // it. Ranks decide together, on rank 0's clock; collective.
  void after_step(long done, double el, int sig, std::ostream &log);
  // The checkpoint at step n (collective; rank 0 writes it, or with
  // parallel HDF5 every rank its box).
  void write(long n);
  // Continues from the checkpoint `file`: InputError unless it was written
  // for this scene; returns its step. Collective.
  long restart(const std::string &file, std::ostream &log);

private:
  void write_boxes(Checkpoint &c, const std::array<std::vector<unsigned char>, 6> &rows);
  Checkpoint read_checked(const std::string &file) const;
  void restore_state(Checkpoint &c);

  const Scene &scene_;
  const RankBox &box_;
  long nsteps_;
  Engine<Scalar, Space> &eng_;
  Receivers<Scalar, Space> &receivers_;
  Snapshots<Scalar, Space> &snapshots_;
  EnergyCheck &energy_;
  std::string key_, path_;
  int every_ = 0;
  double seconds_ = 0, last_ = 0;
};

} // namespace dlm
