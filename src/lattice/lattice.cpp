#include "dlm/lattice/lattice.hpp"

namespace dlm {

const std::array<Offset, kNearestCount> &nearest_offsets() {
  static const std::array<Offset, kNearestCount> offsets = {{
      {1, 1, 0},
      {1, -1, 0},
      {1, 0, 1},
      {1, 0, -1},
      {0, 1, 1},
      {0, 1, -1},
      {-1, -1, 0},
      {-1, 1, 0},
      {-1, 0, -1},
      {-1, 0, 1},
      {0, -1, -1},
      {0, -1, 1},
  }};
  return offsets;
}

const std::array<Offset, kSecondCount> &second_offsets() {
  static const std::array<Offset, kSecondCount> offsets = {{
      {2, 0, 0},
      {0, 2, 0},
      {0, 0, 2},
      {-2, 0, 0},
      {0, -2, 0},
      {0, 0, -2},
  }};
  return offsets;
}

const std::array<Offset, kStencilCount> &stencil_offsets() {
  static const std::array<Offset, kStencilCount> offsets = [] {
    std::array<Offset, kStencilCount> all{};
    for (int n = 0; n < kNearestCount; ++n)
      all[n] = nearest_offsets()[n];
    for (int n = 0; n < kSecondCount; ++n)
      all[kNearestCount + n] = second_offsets()[n];
    return all;
  }();
  return offsets;
}

int stencil_index(const Offset &d) {
  const auto &all = stencil_offsets();
  for (int n = 0; n < kStencilCount; ++n)
    if (all[n] == d)
      return n;
  return -1;
}

std::string to_string(const Offset &d) {
  return "(" + std::to_string(d[0]) + "," + std::to_string(d[1]) + "," + std::to_string(d[2]) + ")";
}

} // namespace dlm
