// Where one axis's halo faces lie in a padded field of a decomposed run, for
// the engine's two-row halo and for the PML's wider window alike: the box
// spans [inset, inset + n) along the axis, the `width` rows inside each face
// go to the rank across it and `width` rows beyond each face come back, over
// the rows [r0, r1) across the axis (j on x, i on y) and every m.
#pragma once

#include "dlm/lattice/fcc_layout.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cstddef>

namespace dlm {

struct HaloFace {
  int axis, width, inset, n, rows, nzh;
  int ci, ri, base; // the slot of (c along, r across, m) is base + c ci + (r - r0) ri + m
  std::size_t face; // slots of one face
  HaloFace(const FccLayout &L, int axis_, int width_, int inset_, int r0, int r1)
      : axis(axis_), width(width_), inset(inset_),
        n(axis_ == 0 ? L.nx - 2 * inset_ : L.ny - 2 * inset_), rows(r1 - r0), nzh(L.nzh),
        ci(axis_ == 0 ? L.nyp * L.nzh : L.nzh), ri(axis_ == 0 ? L.nzh : L.nyp * L.nzh),
        base(axis_ == 0 ? L.index(0, r0, 0) : L.index(r0, 0, 0)),
        face(std::size_t(width_) * (r1 - r0) * L.nzh) {}
  // The engine's own halo: two rows, on x over every j with y's halo rows
  // (so edges and corners follow y's exchange), on y over the box's i.
  static HaloFace rows_of(const FccLayout &L, int axis) {
    return axis == 0 ? HaloFace(L, 0, 2, 0, -2, L.ny + 2) : HaloFace(L, 1, 2, 0, 0, L.nx);
  }
  KOKKOS_INLINE_FUNCTION int slot(int c, int r, int m) const { return base + c * ci + r * ri + m; }
  // Buffer index q of (h, r, m): row h of a face's width.
  KOKKOS_INLINE_FUNCTION std::size_t q(int h, int r, int m) const {
    return (std::size_t(h) * rows + r) * nzh + m;
  }
};

// The send and receive buffers of a set of faces in flight, on the device
// and, for MPI libraries that do not take device pointers, staged on the host.
template <class Field> struct FaceBuffers {
  Field send, recv;
  typename Field::HostMirror send_host, recv_host;
  void ensure(std::size_t n, bool staged) {
    if (send.extent(0) >= n)
      return;
    send = Field("halo_send", n);
    recv = Field("halo_recv", n);
    if (staged) {
      send_host = Kokkos::create_mirror_view(send);
      recv_host = Kokkos::create_mirror_view(recv);
    }
  }
};

} // namespace dlm
