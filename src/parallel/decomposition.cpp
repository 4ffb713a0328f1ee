// Definitions of parallel/decomposition.hpp.
#include "dlm/parallel/decomposition.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace dlm {

namespace {

// Points of part c when n points (even) are split into p parts of whole pairs.
int part_points(int n, int p, int c) {
  const int pairs = n / 2;
  return 2 * (pairs / p + (c < pairs % p ? 1 : 0));
}
int part_origin(int n, int p, int c) {
  int o = 0;
  for (int q = 0; q < c; ++q)
    o += part_points(n, p, q);
  return o;
}

} // namespace

Decomposition plan_decomposition(const std::array<int, 3> &global, int nranks,
                                 const std::array<int, 3> &requested) {
  Decomposition d;
  d.global = global;
  const char *axes = "xyz";
  const bool given = requested[0] > 0 || requested[1] > 0 || requested[2] > 0;
  if (given) {
    for (int a = 0; a < 3; ++a)
      if (requested[a] < 1)
        throw InputError(fmt::format("parallel.ranks: [{}, {}, {}]; allowed: three positive "
                                     "integers (ranks along x, y, z)",
                                     requested[0], requested[1], requested[2]));
    if (requested[2] != 1)
      throw InputError(fmt::format("parallel.ranks: {} ranks along z; allowed: 1 (this version "
                                   "splits x and y only, each rank holding whole z columns)",
                                   requested[2]));
    if (requested[0] * requested[1] != nranks)
      throw InputError(fmt::format("parallel.ranks: [{}, {}, 1] is {} ranks, but the run has {}; "
                                   "allowed: a grid whose product is the number of ranks",
                                   requested[0], requested[1], requested[0] * requested[1],
                                   nranks));
    d.dims = requested;
  } else {
    // The px x py that exchanges the fewest halo points: (px - 1) y-z faces
    // of ny * nz and (py - 1) x-z faces of nx * nz; ties take the larger px.
    double best = std::numeric_limits<double>::infinity();
    for (int px = 1; px <= nranks; ++px) {
      if (nranks % px != 0)
        continue;
      const int py = nranks / px;
      if (px > global[0] / 2 || py > global[1] / 2)
        continue;
      const double faces =
          double(px - 1) * global[1] * global[2] + double(py - 1) * global[0] * global[2];
      if (faces <= best) {
        best = faces;
        d.dims = {px, py, 1};
      }
    }
    if (!(best < std::numeric_limits<double>::infinity()))
      throw InputError(fmt::format("parallel: {} ranks do not fit grid.points [{}, {}, {}]; "
                                   "allowed: at most (points x / 2) x (points y / 2) = {} ranks "
                                   "(every box needs at least one point pair along x and y)",
                                   nranks, global[0], global[1], global[2],
                                   (global[0] / 2) * (global[1] / 2)));
  }
  for (int a = 0; a < 2; ++a)
    if (d.dims[a] > global[a] / 2)
      throw InputError(fmt::format("parallel.ranks: {} ranks along {}, but grid.points has {} "
                                   "points there; allowed: at most {} ranks along {} (every box "
                                   "needs at least one point pair, the depth of the halo)",
                                   d.dims[a], axes[a], global[a], global[a] / 2, axes[a]));
  return d;
}

Box box_of(const Decomposition &d, const std::array<int, 3> &c) {
  Box b;
  for (int a = 0; a < 3; ++a) {
    b.origin[a] = part_origin(d.global[a], d.dims[a], c[a]);
    b.points[a] = part_points(d.global[a], d.dims[a], c[a]);
  }
  return b;
}

int owner_of(const Decomposition &d, const std::array<int, 3> &p) {
  std::array<int, 3> c{0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    const int x = std::clamp(p[a], 0, d.global[a] - 1);
    while (c[a] + 1 < d.dims[a] && part_origin(d.global[a], d.dims[a], c[a] + 1) <= x)
      ++c[a];
  }
  return d.rank_of(c);
}

SiteMedium slice_site_medium(const SiteMedium &whole, const Box &box,
                             const std::array<bool, 3> &periodic) {
  const FccLayout &G = whole.layout;
  SiteMedium s;
  s.rep = whole.rep;
  s.spacing = whole.spacing;
  s.layout = FccLayout(box.points[0], box.points[1], box.points[2]);
  s.table = whole.table;
  s.table_mass = whole.table_mass;
  const FccLayout &L = s.layout;
  const std::size_t n = L.padded_size();
  if (!whole.scale.empty())
    s.scale.resize(n);
  if (!whole.mass.empty())
    s.mass.resize(n);
  if (!whole.index.empty())
    s.index.resize(n);
  if (!whole.full.empty())
    s.full.resize(n);
  for (int i = -2; i < L.nx + 2; ++i)
    for (int j = -2; j < L.ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const std::size_t dst = L.index(i, j, m);
        // The same slot of the whole grid (parity kept: even origins), or
        // the site the whole grid's halo takes its medium from.
        const std::size_t src = halo_source(G, periodic, box.origin[0] + i, box.origin[1] + j, m);
        if (!s.scale.empty())
          s.scale[dst] = whole.scale[src];
        if (!s.mass.empty())
          s.mass[dst] = whole.mass[src];
        if (!s.index.empty())
          s.index[dst] = whole.index[src];
        if (!s.full.empty())
          s.full[dst] = whole.full[src];
      }
  return s;
}

} // namespace dlm

namespace dlm {

Subdomain make_subdomain(const Decomposition &d, int rank, const std::array<bool, 3> &periodic) {
  Subdomain s;
  s.decomposition = d;
  s.rank = rank;
  const auto c = d.coords_of(rank);
  s.box = box_of(d, c);
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      auto n = c;
      n[a] += side == 0 ? -1 : 1;
      if (n[a] < 0 || n[a] >= d.dims[a]) {
        if (!periodic[a])
          continue;
        n[a] = (n[a] + d.dims[a]) % d.dims[a];
      }
      s.neighbour[2 * a + side] = d.rank_of(n);
    }
  return s;
}

} // namespace dlm
