// Lanczos on a symmetric operator, given as callables: the extreme
// eigenvalues of its tridiagonal projection (Ritz values). Ritz values lie
// inside the operator's spectrum, so lambda_max bounds the top from below
// and a negative lambda_min proves a negative eigenvalue.
//
// One implementation for the run's time-step limit (run/operator_limit.hpp:
// plain three-term recurrence, an inner product summed exactly over ranks)
// and perf/stability.cpp's extremes (full reorthogonalisation, rigid
// translations projected out).
#pragma once

#include <functional>
#include <vector>

namespace dlm {

struct LanczosOperator {
  // y = A x (y has x's size; every entry is written).
  std::function<void(const std::vector<double> &x, std::vector<double> &y)> apply;
  // The inner product in which A is symmetric.
  std::function<double(const std::vector<double> &, const std::vector<double> &)> dot;
  // Optional: removes a known null space (say, rigid translations) from a
  // vector, applied to the start and to every new direction.
  std::function<void(std::vector<double> &)> project;
  // false: the three-term recurrence alone (cheap; the top Ritz value
  // converges first and needs no more). true: every new direction is
  // orthogonalised twice against all earlier ones (memory: one vector per
  // iteration), which keeps the lower end free of ghost copies.
  bool full_reorthogonalisation = false;
};

struct RitzValues {
  double lambda_min = 0.0, lambda_max = 0.0;
  int iterations = 0; // steps taken: fewer than asked where the Krylov space closed
};

// At most `iterations` steps from `start` (any nonzero vector; normalised
// here in op.dot). Stops early when the new direction's norm falls below
// 1e-12 of the step's diagonal entry.
RitzValues lanczos(const LanczosOperator &op, std::vector<double> start, int iterations);

} // namespace dlm
