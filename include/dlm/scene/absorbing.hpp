// The absorbing layer a scene asks for: its defaults and its strength.
// Damping eta(d) = eta_max (d / T)^2 over T sites, with
// eta_max = strength * v_max / (T a). The default strength is measured by
// tests/test_boundary.cpp (normal-incidence reflection below 1 %).
#pragma once

namespace dlm {

inline constexpr int kDefaultAbsorbingThickness = 30; // sites
inline constexpr double kDefaultAbsorbingStrength = 15.0;

inline double absorbing_eta_max(double strength, int thickness, double v_max, double a) {
  return strength * v_max / (thickness * a);
}

} // namespace dlm
