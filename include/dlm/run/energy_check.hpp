// The run's blow-up check every output.energy_every steps (and at the last):
// the engine's energy and largest |u| against engine/blow_up.hpp's rule.
#pragma once

#include "dlm/engine/blow_up.hpp"
#include "dlm/run/run.hpp"
#include "dlm/run/sources.hpp"

#include <algorithm>
#include <string>

namespace dlm {

class EnergyCheck {
public:
  // `source_end`: when the sources stop (Sources::end); `partial`: the
  // output's .partial path, named when the run stops.
  EnergyCheck(const Scene &scene, double source_end, const SourceDisplacement &near_source,
              int scalar_bytes, std::string partial)
      : every_(std::max(1, scene.output.energy_every)), spacing_(scene.grid.spacing),
        partial_(std::move(partial)) {
    check_.source_end = source_end;
    check_.overflow_u = near_source.over;
    check_.expected_u = near_source.total;
    check_.precision = scalar_bytes == 4 ? "float" : "double";
  }
  // After step `done` of `nsteps`: throws RunStopped when the run blew up.
  // The same on every rank (energies and extremes are global). `E`: the
  // engine, or a stand-in with energy(), max_displacement() and time().
  template <class E> void after_step(long done, long nsteps, E &eng) {
    if (done % every_ == 0 || done == nsteps) {
      const auto e = eng.energy();
      const std::string stop = check_.check(done, eng.time(), e, eng.max_displacement(), spacing_);
      if (!stop.empty())
        throw RunStopped(stop + " (output left as " + partial_ + ")");
    }
  }
  // The energy the sources put in (a checkpoint keeps it).
  double reference() const { return check_.reference; }
  void set_reference(double r) { check_.reference = r; }

private:
  BlowUpCheck check_;
  int every_ = 1;
  double spacing_ = 0;
  std::string partial_;
};

} // namespace dlm
