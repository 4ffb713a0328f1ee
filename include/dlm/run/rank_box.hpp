// Where this rank's box sits in the grid, as every task of a run sees it:
// one rank holds the whole grid; with a subdomain (README, "Running on many
// processes") a box of it, and rank 0 writes every output.
#pragma once

#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/parallel/decomposition.hpp"

#include <array>
#include <optional>

namespace dlm {

struct RankBox {
  const std::optional<Subdomain> &sub; // empty: one rank, the whole grid
  FccLayout L;                         // this rank's box (the engine's layout)
  FccLayout Lg;                        // the whole grid
  int me = 0, nranks = 1;
  bool root = true;
  std::array<int, 3> o{0, 0, 0}; // the box's origin in the grid

  RankBox(const std::optional<Subdomain> &s, const FccLayout &box, const FccLayout &grid, int rank,
          int ranks)
      : sub(s), L(box), Lg(grid), me(rank), nranks(ranks), root(rank == 0),
        o(s ? s->box.origin : std::array<int, 3>{0, 0, 0}) {}
  // The rank owning a point's column owns the point (boxes split x and y).
  bool owns(const std::array<int, 3> &p) const {
    return !sub || (sub->box.owns(0, p[0]) && sub->box.owns(1, p[1]));
  }
  std::array<int, 3> local(std::array<int, 3> p) const {
    for (int c = 0; c < 3; ++c)
      p[c] -= o[c];
    return p;
  }
};

} // namespace dlm
