#include "dlm/io/gather.hpp"

#include "dlm/parallel/ranks.hpp"

#include <cstring>

namespace dlm {

std::vector<unsigned char>
assemble_owned_items(const std::vector<std::vector<unsigned char>> &parts, std::size_t item_bytes,
                     const std::vector<int> &owner) {
  std::vector<unsigned char> all(owner.size() * item_bytes);
  std::vector<std::size_t> next(parts.size(), 0); // next item of each rank's part
  for (std::size_t q = 0; q < owner.size(); ++q) {
    const int w = owner[q];
    const std::size_t row = next[w]++;
    std::memcpy(all.data() + q * item_bytes, parts[w].data() + row * item_bytes, item_bytes);
  }
  return all;
}

std::vector<unsigned char> gather_owned_items(const std::vector<unsigned char> &mine,
                                              std::size_t item_bytes, const std::vector<int> &owner,
                                              bool decomposed, int root) {
  if (!decomposed)
    return mine;
  const auto parts = gather_bytes(mine, root);
  if (world_rank() != root)
    return {};
  return assemble_owned_items(parts, item_bytes, owner);
}

std::vector<unsigned char> owned_items(const std::vector<unsigned char> &all,
                                       std::size_t item_bytes, const std::vector<int> &owner,
                                       int rank) {
  std::vector<unsigned char> mine;
  for (std::size_t q = 0; q < owner.size(); ++q)
    if (owner[q] == rank)
      mine.insert(mine.end(), all.begin() + q * item_bytes, all.begin() + (q + 1) * item_bytes);
  return mine;
}

std::vector<unsigned char> box_rows(const void *field, const FccLayout &L, std::size_t bytes) {
  std::vector<unsigned char> box;
  box.reserve(std::size_t(L.nx) * L.ny * L.nzh * bytes);
  const auto *f = static_cast<const unsigned char *>(field);
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j) {
      const auto *b = f + std::size_t(L.index(i, j, 0)) * bytes;
      box.insert(box.end(), b, b + L.nzh * bytes);
    }
  return box;
}

void assemble_box_rows(const std::vector<std::vector<unsigned char>> &parts, const Decomposition &d,
                       const FccLayout &G, std::size_t bytes, void *whole) {
  auto *w = static_cast<unsigned char *>(whole);
  for (int r = 0; r < int(parts.size()); ++r) {
    const Box bx = box_of(d, d.coords_of(r));
    std::size_t q = 0;
    for (int i = 0; i < bx.points[0]; ++i)
      for (int j = 0; j < bx.points[1]; ++j, q += G.nzh * bytes)
        std::memcpy(w + std::size_t(G.index(bx.origin[0] + i, bx.origin[1] + j, 0)) * bytes,
                    parts[r].data() + q, G.nzh * bytes);
  }
}

void gather_box_rows(const std::vector<unsigned char> &mine, const Decomposition &d,
                     const FccLayout &G, std::size_t bytes, void *whole, int root) {
  const auto parts = gather_bytes(mine, root);
  if (world_rank() == root)
    assemble_box_rows(parts, d, G, bytes, whole);
}

void box_of_state(const void *whole, const FccLayout &G, const FccLayout &L,
                  const std::array<int, 3> &o, std::size_t bytes, void *box) {
  const auto *w = static_cast<const unsigned char *>(whole);
  auto *b = static_cast<unsigned char *>(box);
  for (int i = -2; i < L.nx + 2; ++i)
    for (int j = -2; j < L.ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const int gi = o[0] + i, gj = o[1] + j;
        unsigned char *to = b + std::size_t(L.index(i, j, m)) * bytes;
        if (gi >= -2 && gi < G.nx + 2 && gj >= -2 && gj < G.ny + 2)
          std::memcpy(to, w + std::size_t(G.index(gi, gj, m)) * bytes, bytes);
        else
          std::memset(to, 0, bytes); // +0, as Scalar(0)
      }
}

std::vector<double> box_of_volume(const double *whole, const FccLayout &G, const FccLayout &L,
                                  const std::array<int, 3> &o) {
  std::vector<double> box(std::size_t(L.nx) * L.ny * L.nz);
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      std::memcpy(&box[(std::size_t(i) * L.ny + j) * L.nz],
                  whole + (std::size_t(o[0] + i) * G.ny + o[1] + j) * G.nz, L.nz * sizeof(double));
  return box;
}

} // namespace dlm
