// The absorbing layers a scene asks for (boundary.absorber), their defaults
// and their strength.
//
// "sponge": damping eta(d) = eta_max (d / T)^2 over T sites,
// with eta_max = strength * v_max / (T a). The default strength is measured
// by tests/test_boundary.cpp (normal-incidence reflection below 1 %).
//
// "pml": a convolutional PML of the lattice over kDefaultPmlThickness sites,
// its profile set for a theoretical reflection boundary.reflection: the
// octahedral form (engine/octahedral_pml.hpp; one uniform isotropic medium,
// no free surface, one process; a layer site some 5-12 interior ones) where
// it runs, else the positive form (engine/perfectly_matched.hpp; some 14-40),
// else the sponge over the same sites, and the run says so.
//
// A scene that gives neither boundary.absorber nor boundary.thickness gets
// the octahedral PML sized in wavelengths over one uniform isotropic medium
// without a free surface, else the sponge (scene.cpp, size_default_layers).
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
