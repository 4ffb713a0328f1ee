// The absorbing layers a scene asks for (boundary.absorber), their defaults
// and their strength.
//
// "sponge" (the default): damping eta(d) = eta_max (d / T)^2 over T sites,
// with eta_max = strength * v_max / (T a). The default strength is measured
// by tests/test_boundary.cpp (normal-incidence reflection below 1 %).
//
// "pml": the convolutional PML of the lattice (engine/perfectly_matched.hpp)
// over kDefaultPmlThickness sites, its profile set for a theoretical
// reflection boundary.reflection. Its echo is 0.1-0.4 % at 0-45 degrees and
// 10 points per wavelength and it is stable over 100 000 steps, but a layer
// site costs some 50 times an interior one (README, "Boundaries"): not yet
// the default. Where it cannot run (more than one rank, a
// medium that varies in the layers) the run falls back to the sponge over
// the same sites and says so.
#pragma once

namespace dlm {

enum class Absorber { Pml, Sponge };

inline constexpr int kDefaultPmlThickness = 12;       // sites
inline constexpr double kDefaultPmlReflection = 1e-3; // of the profile, in theory
inline constexpr int kDefaultAbsorbingThickness = 30; // sites, the sponge
inline constexpr double kDefaultAbsorbingStrength = 15.0;

inline double absorbing_eta_max(double strength, int thickness, double v_max, double a) {
  return strength * v_max / (thickness * a);
}

} // namespace dlm
