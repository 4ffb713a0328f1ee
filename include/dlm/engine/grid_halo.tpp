// Definitions of engine/grid_halo.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS), through
// engine/engine.tpp.
#pragma once

#include "dlm/engine/grid_halo.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>

namespace dlm {

template <class Scalar, class Space>
GridHalo<Scalar, Space>::GridHalo(const FccLayout &L, const GridOptions &grid)
    : L_(L), grid_(grid) {
  if (grid_.subdomain) {
    // Every rank alike, or neighbours would wait on different channels (a
    // box of 4 points next to one of 6 hung so): only if every box has rows
    // two or more away from its faces.
    const Decomposition &d = grid_.subdomain->decomposition;
    overlap_ = grid_.subdomain->split(0) || grid_.subdomain->split(1);
    for (int cx = 0; cx < d.dims[0]; ++cx)
      for (int cy = 0; cy < d.dims[1]; ++cy) {
        const Box b = box_of(d, {cx, cy, 0});
        overlap_ = overlap_ && b.points[0] > 4 && b.points[1] > 4;
      }
  }
}

template <class Scalar, class Space>
template <class Run>
void GridHalo<Scalar, Space>::around(const Field u[3], Run &&run) {
  if (!overlap_) {
    for (int c = 0; c < 3; ++c)
      fill(u[c]);
    run(RowWindow{});
    return;
  }
  // The first split axis's faces fly while the rows two or more away from
  // every face (which need no halo) are stepped; then the frame of rows
  // around them.
  const int first = grid_.subdomain->split(1) ? 1 : 0;
  PendingFaces pending[3];
  for (int c = 0; c < 3; ++c) {
    fill(u[c], 2);
    if (first == 0)
      fill(u[c], 1); // y is not split: its periodic copy comes before x
    pending[c] = begin(u[c], first, c);
  }
  run(RowWindow{2, L_.nx - 2, 2, L_.ny - 2});
  for (int c = 0; c < 3; ++c) {
    end(u[c], first, c, pending[c]);
    if (first == 1)
      fill(u[c], 0); // x after y: its faces carry y's halo rows
  }
  for (const RowWindow &w : {RowWindow{0, 2, 0, -1}, RowWindow{L_.nx - 2, -1, 0, -1},
                             RowWindow{2, L_.nx - 2, 0, 2}, RowWindow{2, L_.nx - 2, L_.ny - 2, -1}})
    run(w);
}

template <class Scalar, class Space>
void GridHalo<Scalar, Space>::open_window(const PmlWindow &window) {
  const Box &w = window.window;
  window_L_ = FccLayout(w.points[0], w.points[1], w.points[2]);
  for (int a = 0; a < 2; ++a)
    window_inset_[a] = window.own.origin[a] - w.origin[a];
  for (int c = 0; c < 3; ++c)
    window_u_[c] = Field("dlm::pml::window_u", window_L_.padded_size());
}

template <class Scalar, class Space> void GridHalo<Scalar, Space>::fill(const Field u[3]) {
  fill(u[0]);
  fill(u[1]);
  fill(u[2]);
}

template <class Scalar, class Space> void GridHalo<Scalar, Space>::fill(Field f) {
  for (int axis : {2, 1, 0})
    fill(f, axis);
}

template <class Scalar, class Space> void GridHalo<Scalar, Space>::fill(Field f, int axis) {
  const FccLayout L = L_;
  if (axis == 2 && grid_.periodic[2]) {
    Kokkos::parallel_for(
        "dlm::halo_z", Kokkos::MDRangePolicy<Space, Kokkos::Rank<2>>({0, 0}, {L.nx, L.ny}),
        KOKKOS_LAMBDA(int i, int j) {
          f(L.index(i, j, 0)) = f(L.index(i, j, L.nz / 2));
          f(L.index(i, j, L.nz / 2 + 1)) = f(L.index(i, j, 1));
        });
  }
  if (axis == 1 && grid_.subdomain && grid_.subdomain->split(1)) {
    exchange(f, 1);
  } else if (axis == 1 && grid_.periodic[1]) {
    Kokkos::parallel_for(
        "dlm::halo_y", Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {L.nx, 2, L.nzh}),
        KOKKOS_LAMBDA(int i, int h, int m) {
          f(L.index(i, -2 + h, m)) = f(L.index(i, L.ny - 2 + h, m));
          f(L.index(i, L.ny + h, m)) = f(L.index(i, h, m));
        });
  }
  if (axis == 0 && grid_.subdomain && grid_.subdomain->split(0)) {
    exchange(f, 0);
  } else if (axis == 0 && grid_.periodic[0]) {
    Kokkos::parallel_for(
        "dlm::halo_x",
        Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {2, L.ny + 4, L.nzh}),
        KOKKOS_LAMBDA(int h, int jp, int m) {
          const int j = jp - 2; // MDRange bounds must be non-negative
          f(L.index(-2 + h, j, m)) = f(L.index(L.nx - 2 + h, j, m));
          f(L.index(L.nx + h, j, m)) = f(L.index(h, j, m));
        });
  }
}

// One axis's halo from the neighbouring ranks (HaloFace::rows_of). The
// faces are packed on the device and sent from it when MPI takes device
// pointers, from host copies otherwise. `slot` (one per field in flight)
// picks the buffers and the message channel.
template <class Scalar, class Space>
PendingFaces GridHalo<Scalar, Space>::begin(Field f, int axis, int slot) {
  const HaloFace hf = HaloFace::rows_of(L_, axis);
  const std::size_t per =
      2 * std::max(HaloFace::rows_of(L_, 0).face, HaloFace::rows_of(L_, 1).face);
  faces_.ensure(3 * per, !kHostSpace<Space>);
  return begin_faces(f, hf, faces_, slot * per, 3 * axis + slot);
}

template <class Scalar, class Space>
void GridHalo<Scalar, Space>::end(Field f, int axis, int slot, PendingFaces &pending) {
  const std::size_t per =
      2 * std::max(HaloFace::rows_of(L_, 0).face, HaloFace::rows_of(L_, 1).face);
  end_faces(f, HaloFace::rows_of(L_, axis), faces_, slot * per, pending);
}

template <class Scalar, class Space>
PendingFaces GridHalo<Scalar, Space>::begin_faces(Field f, const HaloFace &hf,
                                                  FaceBuffers<Field> &b, std::size_t at,
                                                  int channel) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t face = hf.face;
  const Field snd = Kokkos::subview(b.send, std::make_pair(at, at + 2 * face));
  Kokkos::parallel_for(
      "dlm::halo_pack",
      Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {hf.width, hf.rows, hf.nzh}),
      KOKKOS_LAMBDA(int h, int r, int m) {
        snd(hf.q(h, r, m)) = f(hf.slot(hf.inset + h, r, m)); // the rows inside the low face
        snd(face + hf.q(h, r, m)) = f(hf.slot(hf.inset + hf.n - hf.width + h, r, m)); // high
      });
  Space().fence();
  const auto &nb = grid_.subdomain->neighbour;
  Scalar *s = b.send.data() + at, *r = b.recv.data() + at;
  if constexpr (!kHostSpace<Space>) {
    if (!device_aware_mpi()) {
      Kokkos::deep_copy(Kokkos::subview(b.send_host, std::make_pair(at, at + 2 * face)), snd);
      s = b.send_host.data() + at;
      r = b.recv_host.data() + at;
    }
  }
  PendingFaces p = post_faces(channel, nb[2 * hf.axis], nb[2 * hf.axis + 1], s, s + face, r,
                              r + face, face * sizeof(Scalar));
  halo_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

template <class Scalar, class Space>
void GridHalo<Scalar, Space>::end_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b,
                                        std::size_t at, PendingFaces &pending) {
  const auto t0 = std::chrono::steady_clock::now();
  pending.wait();
  const std::size_t face = hf.face;
  const Field rcv = Kokkos::subview(b.recv, std::make_pair(at, at + 2 * face));
  if constexpr (!kHostSpace<Space>) {
    if (!device_aware_mpi())
      Kokkos::deep_copy(rcv, Kokkos::subview(b.recv_host, std::make_pair(at, at + 2 * face)));
  }
  const auto &nb = grid_.subdomain->neighbour;
  const bool lo = nb[2 * hf.axis] >= 0, hi = nb[2 * hf.axis + 1] >= 0;
  Kokkos::parallel_for(
      "dlm::halo_unpack",
      Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {hf.width, hf.rows, hf.nzh}),
      KOKKOS_LAMBDA(int h, int r, int m) {
        if (lo)
          f(hf.slot(hf.inset - hf.width + h, r, m)) = rcv(hf.q(h, r, m));
        if (hi)
          f(hf.slot(hf.inset + hf.n + h, r, m)) = rcv(face + hf.q(h, r, m));
      });
  Space().fence();
  halo_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class Scalar, class Space>
const typename GridHalo<Scalar, Space>::Field *
GridHalo<Scalar, Space>::fill_window(const Field u[3]) {
  const FccLayout L = L_, W = window_L_;
  const int ei = window_inset_[0], ej = window_inset_[1];
  // The box and, on axes not split, the engine's halo rows (walls, periodic
  // copies) as they are; the split axes' wider halo comes from the ranks.
  const int i0 = ei > 0 ? 0 : -2, i1 = ei > 0 ? L.nx : L.nx + 2;
  const int j0 = ej > 0 ? 0 : -2, j1 = ej > 0 ? L.ny : L.ny + 2;
  for (int c = 0; c < 3; ++c) {
    const Field from = u[c], to = window_u_[c];
    Kokkos::parallel_for(
        "dlm::pml_window_copy",
        Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {i1 - i0, j1 - j0, L.nzh}),
        KOKKOS_LAMBDA(int i, int j, int m) {
          to(W.index(i + i0 + ei, j + j0 + ej, m)) = from(L.index(i + i0, j + j0, m));
        });
  }
  const int width = kPmlReach; // the window's own halo rows are not read
  const HaloFace fy(W, 1, width, ej, ei > 0 ? ei : -2, ei > 0 ? ei + L.nx : L.nx + 2),
      fx(W, 0, width, ei, -2, W.ny + 2);
  window_faces_.ensure(3 * 2 * std::max(fx.face, fy.face), !kHostSpace<Space>);
  // y first, then x over every j with y's rows (edges and corners follow).
  for (const HaloFace *hf : {&fy, &fx}) {
    if (!grid_.subdomain->split(hf->axis))
      continue;
    PendingFaces pending[3];
    const std::size_t per = 2 * hf->face;
    for (int c = 0; c < 3; ++c)
      pending[c] = begin_faces(window_u_[c], *hf, window_faces_, c * per, 6 + 3 * hf->axis + c);
    for (int c = 0; c < 3; ++c)
      end_faces(window_u_[c], *hf, window_faces_, c * per, pending[c]);
  }
  return window_u_;
}

template <class Scalar, class Space> void GridHalo<Scalar, Space>::exchange(Field f, int axis) {
  PendingFaces p = begin(f, axis, 0);
  end(f, axis, 0, p);
}

} // namespace dlm
