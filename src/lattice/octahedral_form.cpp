#include "dlm/lattice/octahedral_form.hpp"

#include "dlm/lattice/lattice.hpp"

#include <stdexcept>

namespace dlm {

OctahedralForm octahedral_form(const Stencil &st) {
  auto M = [&](const Offset &d) {
    const int n = stencil_index(d);
    if (n < 0)
      throw std::logic_error("octahedral_form: " + to_string(d) + " is not a stencil offset");
    return Mat3(-st.neighbour[std::size_t(n)]);
  };
  auto e = [](int a, int s) {
    Offset d{0, 0, 0};
    d[std::size_t(a)] = s;
    return d;
  };
  OctahedralForm f;
  for (int a = 0; a < 3; ++a) {
    f.G[a][a] = 4 * M(e(a, 2));
    for (int b = 0; b < 3; ++b)
      if (b != a)
        f.G[a][a] += M(e(a, 1) + e(b, 1)) + M(e(a, 1) - e(b, 1));
  }
  for (int p = 0; p < 3; ++p) {
    const int a = kPairA[p], b = kPairB[p];
    const Mat3 plus = M(e(a, 1) + e(b, 1)), minus = M(e(a, 1) - e(b, 1));
    f.G[a][b] = plus - minus;
    f.G[b][a] = (plus - minus).transpose();
    f.B[p] = 0.5 * (plus + minus);
  }
  return f;
}

const std::array<Offset, 14> &octahedral_neighbours() {
  static const std::array<Offset, 14> n = [] {
    std::array<Offset, 14> o{};
    o[0] = {-1, 0, 0};
    o[1] = {1, 0, 0};
    o[2] = {0, -1, 0};
    o[3] = {0, 1, 0};
    o[4] = {0, 0, -1};
    o[5] = {0, 0, 1};
    int c = 6;
    for (int sz = -1; sz <= 1; sz += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sx = -1; sx <= 1; sx += 2)
          o[std::size_t(c++)] = {sx, sy, sz};
    return o;
  }();
  return n;
}

} // namespace dlm
