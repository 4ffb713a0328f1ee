// The time-step limit of a heterogeneous lattice from its assembled operator:
// the per-medium certificate bounds each medium alone, but where media meet
// (a density contrast of 30 or more, an anisotropic/isotropic interface) the
// mixed operator M^-1 K can have a larger top eigenvalue. A few Lanczos
// iterations of the engine's own force kernel estimate it.
#pragma once

#include "dlm/engine/engine.hpp"

namespace dlm {

// Ritz values lie inside the spectrum, so the estimate is raised by this
// factor before it gives dt: plain Lanczos' top Ritz value after 60
// iterations is within a fraction of a percent of the top of a lattice's
// spectrum (tests/test_operator_limit.cpp), and Verlet is stable for
// dt < 2 / sqrt(lambda_max).
inline constexpr double kOperatorMargin = 1.03;

struct OperatorLimit {
  double lambda_max = 0.0; // 1/s^2: largest Ritz value of M^-1 K
  double dt_limit = 0.0;   // s: 2 / sqrt(kOperatorMargin * lambda_max)
  int iterations = 0;
};

// Plain Lanczos in the M inner product from a random start (seed), on the
// engine's accelerations; leaves the engine's displacements at zero.
//
// An engine of one rank's box (origin: the box's first point in the whole
// grid) makes the call collective, and its result is the one a single
// process gets, to the bit: each site's start value is a function of its
// place in the whole grid, not of the order of visits, and every inner
// product is summed exactly (in fixed point), so the order in which ranks
// add their parts does not matter.
template <class Scalar, class Space>
OperatorLimit operator_limit(Engine<Scalar, Space> &eng, int iterations = 60, unsigned seed = 1,
                             const std::array<int, 3> &origin = {0, 0, 0});

} // namespace dlm
