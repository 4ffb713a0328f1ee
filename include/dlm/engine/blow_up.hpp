// Stops a run that blows up: a non-finite displacement, or an energy far
// above what the sources put in (measured until they stop).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace dlm {

struct BlowUpCheck {
  double source_end = 0.0; // s; energies up to here set the reference
  double factor = 100.0;   // allowed growth over the reference
  double reference = 0.0;
  // Overflow (run.cpp, source_displacement_check): the |u| above which the
  // run's arithmetic overflows (the energy's products, about
  // (2/dt_max)^2 |u|^2, pass the largest float or double), the sources'
  // near-source displacement estimate, and the largest |u| at the last check.
  double overflow_u = INFINITY;
  double expected_u = 0.0;
  std::string precision = "float";
  double last_u = 0.0;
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
    if (!x.finite || !std::isfinite(E)) {
      // An energy that overflows while every displacement is finite is an
      // overflow; so is a non-finite value where |u| was already within a
      // factor 4 of the overflow (not a normal size growing exponentially).
      const double before = std::max(last_u, expected_u);
      if ((x.finite && !std::isfinite(E)) || 4 * before >= overflow_u ||
          (x.finite && 4 * x.value >= overflow_u)) {
        char u[160];
        std::snprintf(u, sizeof u,
                      "the largest |u| is %.3g m (%.3g m at the last check, %.3g m expected "
                      "near the sources)",
                      x.finite ? x.value : INFINITY, last_u, expected_u);
        char lim[96];
        std::snprintf(lim, sizeof lim, "%.3g m", overflow_u);
        return "blow-up: " + precision + " overflow at " + where() + ": " + u +
               ", and the energy's " + precision +
               " products (about (2/dt_max)^2 |u|^2) overflow above |u| = " + lim +
               "; this is the source amplitude, not the time step; remedy: " +
               (precision == "float" ? "lattice.precision = \"double\" or smaller "
                                       "source amplitudes (the displacements scale with them)"
                                     : "smaller source amplitudes (the displacements scale "
                                       "with them)");
      }
      return "blow-up: non-finite displacement at " + where() + cause;
    }
    last_u = x.value;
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
