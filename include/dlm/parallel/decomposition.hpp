// The Cartesian decomposition of the cubic index grid over MPI ranks: which
// box of points each rank owns. No MPI here: the plan is pure arithmetic, so
// every rank computes the same one, and bad rank grids are refused before any
// message is sent.
//
// Only x and y are split (a grid of px x py pencils, each holding whole
// z columns): the row kernels then run every column exactly as one process
// does, which keeps a decomposed run bit-identical to a single one, and the
// free surface (the z- face) stays on every rank.
#pragma once

#include "dlm/lattice/site_medium.hpp"

#include <array>

namespace dlm {

struct Decomposition {
  std::array<int, 3> global{0, 0, 0}; // cubic index points of the whole grid
  std::array<int, 3> dims{1, 1, 1};   // ranks per axis (dims[2] == 1)
  int ranks() const { return dims[0] * dims[1] * dims[2]; }
  // The rank at grid coordinates c (x slowest) and the coordinates of a rank.
  int rank_of(const std::array<int, 3> &c) const {
    return (c[0] * dims[1] + c[1]) * dims[2] + c[2];
  }
  std::array<int, 3> coords_of(int rank) const {
    return {rank / (dims[1] * dims[2]), (rank / dims[2]) % dims[1], rank % dims[2]};
  }
};

// One rank's box: cubic index points [origin, origin + points) per axis.
// Every origin and extent is even, so a site's parity (i + j + k even) is the
// same in the box's own indexing as in the grid's.
struct Box {
  std::array<int, 3> origin{0, 0, 0}, points{0, 0, 0};
  bool owns(int axis, int c) const { return c >= origin[axis] && c < origin[axis] + points[axis]; }
};

// The rank grid for `nranks` ranks: `requested` (parallel.ranks; zeros mean
// "choose") or, when none is given, the px x py with px * py = nranks whose
// boxes exchange the fewest halo points. Throws InputError naming
// parallel.ranks for grids that do not fit (pz != 1, a product other than the
// number of ranks, more ranks along an axis than point pairs on it).
Decomposition plan_decomposition(const std::array<int, 3> &global, int nranks,
                                 const std::array<int, 3> &requested = {0, 0, 0});

// The box of the rank at grid coordinates c: each axis's point pairs are
// shared out as evenly as they go, the first boxes taking one pair more.
Box box_of(const Decomposition &d, const std::array<int, 3> &c);

// The rank that owns the cubic index point p (clamped into the grid).
int owner_of(const Decomposition &d, const std::array<int, 3> &p);

// The part of a whole-grid medium a box needs: its points and the two-row
// halo around them, with the values the whole grid has there (a neighbour's
// sites, a periodic image, or the nearest site behind a wall), so the springs
// that cross a box face see exactly the coefficients one process sees.
SiteMedium slice_site_medium(const SiteMedium &whole, const Box &box,
                             const std::array<bool, 3> &periodic);

} // namespace dlm

namespace dlm {

// What an engine needs to step one box of a decomposed grid: the box, and
// the rank across each face (2 axis + 0: the lower, + 1: the upper; -1
// where the grid ends without a periodic wrap).
struct Subdomain {
  Decomposition decomposition;
  int rank = 0;
  Box box;
  std::array<int, 6> neighbour{-1, -1, -1, -1, -1, -1};
  bool split(int axis) const { return decomposition.dims[axis] > 1; }
};

Subdomain make_subdomain(const Decomposition &d, int rank, const std::array<bool, 3> &periodic);

} // namespace dlm
