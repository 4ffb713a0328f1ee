// A run's receivers: which rank samples each, the samples every
// output.receiver_every steps, their gather to rank 0 and the traces
// written at the end (displacement, and velocity by centred differences).
#pragma once

#include "dlm/engine/engine.hpp"
#include "dlm/io/output.hpp"
#include "dlm/run/rank_box.hpp"
#include "dlm/run/receiver_traces.hpp"
#include "dlm/scene/scene.hpp"

#include <utility>
#include <vector>

namespace dlm {

template <class Scalar, class Space> class Receivers {
public:
  using Samples = decltype(std::declval<const Engine<Scalar, Space> &>().recorded());
  // Gives the engine this rank's receivers (Engine::set_receivers).
  Receivers(const Scene &scene, const RankBox &box, long nsteps, Engine<Scalar, Space> &eng);
  bool empty() const { return weights_.empty(); }
  std::size_t size() const { return weights_.size(); }
  int every() const { return every_; }
  int samples() const { return samples_; }
  // The rank that samples receiver r.
  const std::vector<int> &owner() const { return owner_; }
  // At step n: a sample, every `every()` steps.
  void record(long n) {
    if (n % every_ == 0)
      eng_.record(int(n / every_));
  }
  // The samples of every rank, in the scene's order, at rank 0 (a host array
  // [3 * receiver + component][sample]); collective.
  Samples gathered() const;
  // This rank's samples from a checkpoint's (every receiver's, raw bytes).
  void restore(const std::vector<unsigned char> &all);
  // The traces of `rec` (gathered()), with the time step `dt`.
  ReceiverTraces traces(const Samples &rec, double dt) const;
  // /receivers of the output, in the run's precision.
  void write(RunOutput &out, const ReceiverTraces &tr) const;

private:
  const Scene &scene_;
  const RankBox &box_;
  Engine<Scalar, Space> &eng_;
  int every_ = 1, samples_ = 0;
  std::vector<std::vector<SiteWeight>> weights_; // every receiver's, grid indices
  std::vector<int> owner_;
};

} // namespace dlm
