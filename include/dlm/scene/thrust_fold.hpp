// The generated model of `[model] generate = "thrust-fold"`: a deterministic
// overthrust-like structure, layered with depth, folded and thrust.
#pragma once

#include <array>
#include <cmath>

namespace dlm {

// P velocity (m/s) at (x, y, z) in a box of size L, between vp_range.
double thrust_fold_vp(double x, double y, double z, const std::array<double, 3> &L,
                      const std::array<double, 2> &vp_range);
// Gardner-type density (kg/m^3) for a P velocity in m/s.
inline double gardner_rho(double vp) { return 310.0 * std::pow(vp, 0.25); }

} // namespace dlm
