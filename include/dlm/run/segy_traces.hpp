// output.segy: the receiver traces as SEG-Y shot gathers next to the HDF5
// file, PREFIX.sgy (displacement) and PREFIX_velocity.sgy.
#pragma once

#include "dlm/run/receiver_traces.hpp"
#include "dlm/scene/scene.hpp"

namespace dlm {

class SegyTraces {
public:
  // SEG-Y's 2-byte interval and count fields are checked here, before the
  // run and not after it: InputError naming output.segy (also when the
  // scene has no receivers). Nothing is checked without output.segy.
  SegyTraces(const Scene &scene, std::size_t receivers, double interval_s, int samples);
  bool wanted() const { return wanted_; }
  // Writes the gathers (moves the traces out of `tr`); rank 0 only.
  void write(ReceiverTraces &tr) const;

private:
  const Scene &scene_;
  bool wanted_ = false;
};

} // namespace dlm
