// The uniform lattice operator written at the FCC lattice's octahedral holes
// (the points q with i + j + k odd, one per site): the lattice energy is,
// exactly (to rounding),
//   E = 1/2 sum_q [ sum_ab D_a u . G_ab D_b u + 2 sum_{a<b} R_ab u . B_ab R_ab u ]
// with the differences at q
//   D_a u(q) = (u(q + e_a) - u(q - e_a)) / 2,
//   A_a u(q) = (u(q + e_a) + u(q - e_a)) / 2,  R_ab = A_a - A_b,
// and, from the stencil's springs M_d = -K_d (engine/stencil.hpp's blocks),
//   G_aa = 4 M_(2e_a) + sum_(b != a) (M_(e_a+e_b) + M_(e_a-e_b)),
//   G_ab = M_(e_a+e_b) - M_(e_a-e_b),  B_ab = (M_(e_a+e_b) + M_(e_a-e_b)) / 2.
// Why: each second-neighbour bond is 2 D_a at its midpoint, and each
// nearest-neighbour bond x -> x + e_a + e_b is D_a + D_b -+ R_ab at the two
// holes x + e_a and x + e_b, half its energy to each. The D-term is a
// staggered-grid elastic operator, the R-term (O(k^4)) what the lattice adds
// to it; a perfectly matched layer stretches both (engine/octahedral_pml.hpp).
// For the R-term's stretch, R_ab is split by axis as rho_a - rho_b with
//   rho_a = A_a u - u_est(q),  u_est = (1/4) sum_6 faces - (1/16) sum_8 corners
// (an estimate of u at q to O(h^4)), which cancels in the difference.
#pragma once

#include "dlm/lattice/springs.hpp"
#include "dlm/linalg.hpp"

#include <array>

namespace dlm {

struct OctahedralForm {
  std::array<std::array<Mat3, 3>, 3> G; // G[a][b], G[b][a] = G[a][b]^T
  std::array<Mat3, 3> B;                // pairs (x, y), (x, z), (y, z)
};

// Axis pair of B's slot p: (0, 1), (0, 2), (1, 2).
inline constexpr int kPairA[3] = {0, 0, 1};
inline constexpr int kPairB[3] = {1, 2, 2};

OctahedralForm octahedral_form(const Stencil &st);

// The 14 sites about an octahedral hole q: its 6 faces q -+ e_x, q -+ e_y,
// q -+ e_z, then its 8 corners q + (sx, sy, sz), sx fastest, -1 first; and
// the same 14 holes about a site.
const std::array<Offset, 14> &octahedral_neighbours();

} // namespace dlm
