// Geometry of the DLM lattice.
//
// The paper's lattice unit is read on a cubic index grid of spacing a: a site
// (i, j, k) sits at x = a * (i, j, k). Every spring of the model joins sites of
// equal parity (i + j + k even), so dlm simulates one face-centred cubic (FCC)
// lattice only: cube edge 2a, nearest neighbours at a*sqrt(2), volume
// V_eff = 2 a^3 per particle (the paper's V_eff). See ../shared/notes/method.md.
//
// The force on a site couples it to its 12 nearest ("edge") neighbours
// (+-1, +-1, 0) and permutations and, through the pi/2 angles, to the 6 second
// neighbours (+-2, 0, 0) and permutations: the paper's 18 neighbours.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace dlm {

// An integer offset on the cubic index grid, in units of a.
using Offset = std::array<int, 3>;

inline constexpr int kNearestCount = 12;
inline constexpr int kSecondCount = 6;
inline constexpr int kStencilCount = kNearestCount + kSecondCount; // 18

// The 12 nearest-neighbour offsets. Entries n and n + 6 are antipodal, and
// entry n < 6 is the bond a particle owns (one per antipodal pair).
const std::array<Offset, kNearestCount> &nearest_offsets();

// The 6 second-neighbour offsets (+-2,0,0), (0,+-2,0), (0,0,+-2); entries n and
// n + 3 are antipodal.
const std::array<Offset, kSecondCount> &second_offsets();

// nearest_offsets() followed by second_offsets(): the 18 coupled neighbours.
const std::array<Offset, kStencilCount> &stencil_offsets();

// Index in stencil_offsets() of an offset, or -1 if it is not a neighbour.
int stencil_index(const Offset &d);

// The site itself and its 18 neighbours numbered 0 (the origin) and 1 + q
// (stencil_offsets()[q]); -1 for any other offset.
inline int site_index(const Offset &d) {
  return d == Offset{0, 0, 0} ? 0 : (stencil_index(d) < 0 ? -1 : 1 + stencil_index(d));
}

inline Offset operator+(const Offset &a, const Offset &b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Offset operator-(const Offset &a, const Offset &b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Offset operator-(const Offset &a) { return {-a[0], -a[1], -a[2]}; }

std::string to_string(const Offset &d);

} // namespace dlm
