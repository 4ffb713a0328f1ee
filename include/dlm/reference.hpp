// Independent references for verification (host, double precision).
#pragma once

#include <array>
#include <functional>

namespace dlm {

// Displacement (m) at offset x (m) from a point force F(t) n (N) in a
// homogeneous isotropic whole space: the Stokes solution, Aki & Richards
// (2002) eq. 4.23, near field included. `force(t)` is F(t), zero for t <= 0
// (shift your wavelet). The near-field integral int_{r/vp}^{r/vs} tau F(t-tau)
// dtau is evaluated by composite Simpson with `samples` intervals.
std::array<double, 3> stokes_point_force(const std::array<double, 3> &x,
                                         const std::array<double, 3> &n, double vp, double vs,
                                         double rho, const std::function<double(double)> &force,
                                         double t, int samples = 400);

} // namespace dlm
