#include "dlm/scene/thrust_fold.hpp"

#include <algorithm>

namespace dlm {

double thrust_fold_vp(double x, double y, double z, const std::array<double, 3> &L,
                      const std::array<double, 2> &vp_range) {
  // Six layers whose tops are folded (anticline along y) and offset by a
  // thrust fault dipping from the surface at 40% of x to depth.
  const double fold =
      0.10 * L[2] * std::sin(M_PI * x / L[0]) * std::cos(0.5 * M_PI * (y / L[1] - 0.5));
  const double fault_x = 0.40 * L[0] + 0.6 * z;
  const double uplift = x > fault_x ? 0.15 * L[2] : 0.0;
  const double depth = std::min(std::max(z + fold + uplift, 0.0), L[2]);
  const int layer = std::min(5, int(6.0 * depth / L[2]));
  return vp_range[0] + (vp_range[1] - vp_range[0]) * layer / 5.0;
}

} // namespace dlm
