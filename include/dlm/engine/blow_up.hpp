// Stops a run that blows up: a non-finite displacement, or an energy far
// above what the sources put in (measured until they stop).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

namespace dlm {

struct BlowUpCheck {
  double source_end = 0.0; // s; energies up to here set the reference
  double factor = 100.0;   // allowed growth over the reference
  double reference = 0.0;
  // Returns an empty string, or the message that stops the run.
  template <class Energy, class Extreme>
  std::string check(long step, double t, const Energy &e, const Extreme &x, double spacing) {
    // Verlet conserves its discrete energy even above dt_max (it is then
    // indefinite, and the kinetic part grows while the total stays put), so
    // the kinetic part is watched too.
    const double E = std::max(std::abs(e.total()), e.kinetic);
    auto where = [&] {
      return "step " + std::to_string(step) + ", t = " + std::to_string(t) + " s, site (" +
             std::to_string(x.site[0]) + "," + std::to_string(x.site[1]) + "," +
             std::to_string(x.site[2]) + ") at x = (" + std::to_string(x.site[0] * spacing) + ", " +
             std::to_string(x.site[1] * spacing) + ", " + std::to_string(x.site[2] * spacing) +
             ") m";
    };
    const std::string cause = "; likely cause: a time step above the stability limit or a "
                              "lattice-unstable medium (run `dlm medium` on it)";
    if (!x.finite || !std::isfinite(E))
      return "blow-up: non-finite displacement at " + where() + cause;
    if (t <= source_end || reference == 0.0) {
      reference = std::max(reference, std::abs(E));
      return "";
    }
    if (std::abs(E) > factor * reference)
      return "blow-up: energy " + std::to_string(E) + " J exceeds " + std::to_string(factor) +
             " x the injected " + std::to_string(reference) + " J at " + where() +
             " (largest |u| there)" + cause;
    return "";
  }
};

} // namespace dlm
