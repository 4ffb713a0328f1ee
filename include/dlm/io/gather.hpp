// The gathers and scatters of a decomposed run's outputs: each rank's part
// of a receiver table, a snapshot's points or a field's box, put together
// at rank 0 in the whole grid's order, and a whole array (from a checkpoint)
// cut back into one rank's part. Raw bytes and layouts only (no Kokkos): the
// run's tasks (run/) wrap them around the engine's fields. The collectives
// are in gather_* and must be called by every rank; assemble_* and the
// scatters are their pure halves (testable without ranks). Implemented in
// src/io/gather.cpp.
#pragma once

#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/parallel/decomposition.hpp"

#include <array>
#include <cstddef>
#include <vector>

namespace dlm {

// Items of `item_bytes` each (a receiver's three rows, a point's value),
// item q owned by rank owner[q]; `parts[r]`: rank r's items, in the order of
// q. Returns every item in the order of q.
std::vector<unsigned char>
assemble_owned_items(const std::vector<std::vector<unsigned char>> &parts, std::size_t item_bytes,
                     const std::vector<int> &owner);
// The same from this rank's items (`mine`), at `root` (empty elsewhere);
// collective. With `decomposed` false, `mine` itself.
std::vector<unsigned char> gather_owned_items(const std::vector<unsigned char> &mine,
                                              std::size_t item_bytes, const std::vector<int> &owner,
                                              bool decomposed, int root = 0);
// This rank's items of `all` (every item in the order of q): those with
// owner[q] == rank, in order.
std::vector<unsigned char> owned_items(const std::vector<unsigned char> &all,
                                       std::size_t item_bytes, const std::vector<int> &owner,
                                       int rank);

// A field's rows in a box (layout L, padded, elements of `bytes`):
// [L.nx][L.ny][L.nzh] slots from `field`, the halo rows left out.
std::vector<unsigned char> box_rows(const void *field, const FccLayout &L, std::size_t bytes);
// Each rank's box_rows (`parts`, rank order) copied into `whole`, a padded
// array of the whole grid's layout G, at its box of `d`.
void assemble_box_rows(const std::vector<std::vector<unsigned char>> &parts, const Decomposition &d,
                       const FccLayout &G, std::size_t bytes, void *whole);
// gather_bytes of this rank's box_rows, assembled into `whole` at `root`
// (nothing written elsewhere); collective.
void gather_box_rows(const std::vector<unsigned char> &mine, const Decomposition &d,
                     const FccLayout &G, std::size_t bytes, void *whole, int root = 0);

// A box's padded array (layout L, its halo included) from the whole grid's
// padded array (layout G) at box origin `o`; slots outside G's own padding
// are zero.
void box_of_state(const void *whole, const FccLayout &G, const FccLayout &L,
                  const std::array<int, 3> &o, std::size_t bytes, void *box);
// A box's [L.nx][L.ny][L.nz] values of a whole [G.nx][G.ny][G.nz] volume.
std::vector<double> box_of_volume(const double *whole, const FccLayout &G, const FccLayout &L,
                                  const std::array<int, 3> &o);

} // namespace dlm
