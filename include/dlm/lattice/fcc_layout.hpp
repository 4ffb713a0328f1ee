// Compact FCC indexing of the sites, shared by the host setup and every
// kernel. No Kokkos here: SiteMedium and the host code hold a layout too.
//
// The lattice has sites (i, j, k) of the cubic index grid with i + j + k
// even, i in [0, nx), j in [0, ny), k in [0, nz), all of nx, ny, nz even.
// Along a row (i, j) only every second k is a site, so a row is stored with
// m = (k + 2) / 2: k = 2 (m - 1) + ((i + j) & 1), m in [1, nz/2]. The arrays
// are padded by a halo of 2 rows in i and j and one slot in m on each side,
// which holds every neighbour of the 18-site stencil:
//   index(i, j, m) = ((i + 2) * nyp + (j + 2)) * nzh + m,
//   nyp = ny + 4, nzh = nz / 2 + 2.
// The halo holds zero displacement (a rigid wall behind the absorbing
// layers) or, on periodic axes, a copy of the opposite side. Moving by
// (di, dj, dk) changes the index by di*nyp*nzh + dj*nzh + dm, where dm depends
// on the row parity p = (i + j) & 1: dm = floor((dk + p) / 2).
#pragma once

#include "dlm/core/host_device.hpp"
#include "dlm/lattice/lattice.hpp"

#include <array>
#include <cstddef>

namespace dlm {

struct FccLayout {
  int nx = 0, ny = 0, nz = 0; // cubic index points per axis (even)
  int nyp = 0, nzh = 0;       // padded row counts

  FccLayout() = default;
  FccLayout(int nx_, int ny_, int nz_)
      : nx(nx_), ny(ny_), nz(nz_), nyp(ny_ + 4), nzh(nz_ / 2 + 2) {}

  DLM_HOST_DEVICE int index(int i, int j, int m) const {
    return ((i + 2) * nyp + (j + 2)) * nzh + m;
  }
  DLM_HOST_DEVICE static int parity(int i, int j) { return (i + j) & 1; }
  DLM_HOST_DEVICE static int k_of(int i, int j, int m) { return 2 * (m - 1) + ((i + j) & 1); }
  DLM_HOST_DEVICE static int m_of(int k) { return (k + 2) >> 1; } // floor((k+2)/2)
  // Index offset of a move by (di, dj, dk) from a row of parity p.
  DLM_HOST_DEVICE int offset(int di, int dj, int dk, int p) const {
    const int dm = (dk + p + 4) / 2 - 2; // floor((dk + p) / 2) for dk + p >= -4
    return (di * nyp + dj) * nzh + dm;
  }
  // The (i, j, m) of padded slot s (halo rows have i or j in [-2, 0) or >= n).
  DLM_HOST_DEVICE void site_of(std::size_t s, int &i, int &j, int &m) const {
    m = int(s % std::size_t(nzh));
    const int r = int(s / std::size_t(nzh));
    i = r / nyp - 2;
    j = r % nyp - 2;
  }
  std::size_t padded_size() const { return std::size_t(nx + 4) * nyp * nzh; }
  std::size_t sites() const { return std::size_t(nx) * ny * nz / 2; }
};

// Compact offsets of the 18 stencil neighbours for each row parity.
struct StencilOffsets {
  int off[2][kStencilCount];
};
inline StencilOffsets stencil_compact_offsets(const FccLayout &L) {
  StencilOffsets s{};
  for (int p = 0; p < 2; ++p)
    for (int n = 0; n < kStencilCount; ++n) {
      const Offset &d = stencil_offsets()[n];
      s.off[p][n] = L.offset(d[0], d[1], d[2], p);
    }
  return s;
}

// The interior site whose medium a padded (possibly halo) slot takes: its
// periodic image on periodic axes, the nearest interior site otherwise.
inline std::size_t halo_source(const FccLayout &L, const std::array<bool, 3> &periodic, int i,
                               int j, int m) {
  int c[3] = {i, j, FccLayout::k_of(i, j, m)};
  const int n[3] = {L.nx, L.ny, L.nz};
  int clamped = -1;
  for (int a = 0; a < 3; ++a) {
    if (c[a] >= 0 && c[a] < n[a])
      continue;
    if (periodic[a]) {
      c[a] = ((c[a] % n[a]) + n[a]) % n[a];
    } else {
      c[a] = c[a] < 0 ? 0 : n[a] - 1;
      clamped = a;
    }
  }
  if (((c[0] + c[1] + c[2]) & 1) != 0) // clamping broke the parity: step inwards
    c[clamped] += c[clamped] == 0 ? 1 : -1;
  return std::size_t(L.index(c[0], c[1], FccLayout::m_of(c[2])));
}

} // namespace dlm
