// The grid's edges as the kernels see them: each field's two-row halo, filled
// from the opposite side on periodic axes and from the neighbouring ranks on
// the split axes of a decomposed run (overlapped with the interior's rows
// where every box allows it), and a decomposed PML's wider window of the
// displacement with its own halo.
//
// Declarations only: the members are defined in engine/grid_halo.tpp and
// instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/halo_faces.hpp"
#include "dlm/engine/launch.hpp"
#include "dlm/engine/perfectly_matched.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/parallel/decomposition.hpp"
#include "dlm/parallel/ranks.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cstddef>
#include <optional>

namespace dlm {

struct GridOptions {
  std::array<bool, 3> periodic{false, false, false};
  bool free_surface = false; // truncated lattice at the top (k < 0)
  // One box of a grid decomposed over MPI ranks (parallel/decomposition.hpp):
  // the medium given is that box's slice, halos on split axes come from the
  // neighbouring ranks, the layers' profiles and the reductions (energy,
  // largest displacement) are the whole grid's. Unset: one process.
  std::optional<Subdomain> subdomain;
};

template <class Scalar, class Space> class GridHalo {
public:
  using Mem = typename Space::memory_space;
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, Mem>;

  GridHalo(const FccLayout &L, const GridOptions &grid);

  // A decomposed step overlaps its halo exchange with the interior's rows.
  bool overlaps() const { return overlap_; }
  // Fills u's halo around `run`, which runs a pass over a RowWindow: in one
  // piece, or the interior while the first split axis's faces fly, then the
  // frame of rows around it. Each row's arithmetic is the same either way.
  template <class Run> void around(const Field u[3], Run &&run);

  // Wall time spent in halo exchanges with other ranks (packing, messages,
  // unpacking), seconds since construction.
  double exchange_s() const { return halo_s_; }

  // A decomposed run's PML: its window (the box widened on the split axes).
  void open_window(const PmlWindow &window);
  bool has_window() const { return window_u_[0].extent(0) > 0; }
  const Field *window() const { return window_u_; }

  // nvcc rejects an extended __host__ __device__ lambda (KOKKOS_LAMBDA) inside
  // a private or protected member function, so the members below that launch
  // lambdas are public.
  //
  // Periodic axes: copy the opposite side into the halo (z, then y, then x);
  // split axes of a decomposed run: the neighbouring ranks' faces.
  void fill(const Field u[3]);
  void fill(Field f);
  void fill(Field f, int axis); // one axis's part, as above
  void exchange(Field f, int axis);
  PendingFaces begin(Field f, int axis, int slot);
  void end(Field f, int axis, int slot, PendingFaces &pending);
  // One set of faces to and from the ranks across hf's axis, buffered at
  // `at` of b, on message channel `channel`.
  PendingFaces begin_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b, std::size_t at,
                           int channel);
  void end_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b, std::size_t at,
                 PendingFaces &pending);
  // u (halo filled) into the PML's window, its wider halo from the
  // neighbouring ranks; returns the window's fields.
  const Field *fill_window(const Field u[3]);

private:
  FccLayout L_;
  GridOptions grid_;
  bool overlap_ = false;
  FaceBuffers<Field> faces_; // halo faces of a decomposed run: lo | hi, per field
  // A decomposed run's PML: the displacement over its window (layout
  // window_L_, the box at window_inset_ on x and y) and its faces.
  FccLayout window_L_;
  int window_inset_[2] = {0, 0};
  Field window_u_[3];
  FaceBuffers<Field> window_faces_;
  double halo_s_ = 0;
};

#define DLM_EXTERN_GRID_HALO(T, S) extern template class GridHalo<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_GRID_HALO)
#undef DLM_EXTERN_GRID_HALO

} // namespace dlm
