// Displacement state on the FCC sites, as structure-of-arrays Kokkos Views.
//
// Compact FCC indexing. The lattice has sites (i, j, k) of the cubic index
// grid with i + j + k even, i in [0, nx), j in [0, ny), k in [0, nz), all of
// nx, ny, nz even. Along a row (i, j) only every second k is a site, so a row
// is stored with m = (k + 2) / 2: k = 2 (m - 1) + ((i + j) & 1), m in
// [1, nz/2]. The arrays are padded by a halo of 2 rows in i and j and one
// slot in m on each side, which holds every neighbour of the 18-site stencil:
//   index(i, j, m) = ((i + 2) * nyp + (j + 2)) * nzh + m,
//   nyp = ny + 4, nzh = nz / 2 + 2.
// The halo holds zero displacement (a rigid wall behind the absorbing
// layers) or, on periodic axes, a copy of the opposite side. Moving by
// (di, dj, dk) changes the index by di*nyp*nzh + dj*nzh + dm, where dm depends
// on the row parity p = (i + j) & 1: dm = floor((dk + p) / 2).
#pragma once

#include "dlm/lattice.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cstddef>

namespace dlm {

struct FccLayout {
  int nx = 0, ny = 0, nz = 0; // cubic index points per axis (even)
  int nyp = 0, nzh = 0;       // padded row counts

  FccLayout() = default;
  FccLayout(int nx_, int ny_, int nz_)
      : nx(nx_), ny(ny_), nz(nz_), nyp(ny_ + 4), nzh(nz_ / 2 + 2) {}

  KOKKOS_INLINE_FUNCTION int index(int i, int j, int m) const {
    return ((i + 2) * nyp + (j + 2)) * nzh + m;
  }
  KOKKOS_INLINE_FUNCTION static int parity(int i, int j) { return (i + j) & 1; }
  KOKKOS_INLINE_FUNCTION static int k_of(int i, int j, int m) { return 2 * (m - 1) + ((i + j) & 1); }
  KOKKOS_INLINE_FUNCTION static int m_of(int k) { return (k + 2) >> 1; } // floor((k+2)/2)
  // Index offset of a move by (di, dj, dk) from a row of parity p.
  KOKKOS_INLINE_FUNCTION int offset(int di, int dj, int dk, int p) const {
    const int dm = (dk + p + 4) / 2 - 2; // floor((dk + p) / 2) for dk + p >= -4
    return (di * nyp + dj) * nzh + dm;
  }
  std::size_t padded_size() const { return std::size_t(nx + 4) * nyp * nzh; }
  std::size_t sites() const { return std::size_t(nx) * ny * nz / 2; }
  int rows_m() const { return nz / 2; } // interior m count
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

template <class Scalar, class Space> struct State {
  using memory_space = typename Space::memory_space;
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, memory_space>;

  FccLayout layout;
  Field ux, uy, uz;             // u(t)
  Field px, py, pz;             // u(t - dt), overwritten in place by u(t + dt)

  explicit State(const FccLayout &L)
      : layout(L), ux("ux", L.padded_size()), uy("uy", L.padded_size()),
        uz("uz", L.padded_size()), px("ux_prev", L.padded_size()),
        py("uy_prev", L.padded_size()), pz("uz_prev", L.padded_size()) {}

  // After a step the "previous" arrays hold u(t + dt): swap the roles.
  void swap_levels() {
    std::swap(ux, px);
    std::swap(uy, py);
    std::swap(uz, pz);
  }
};

} // namespace dlm
