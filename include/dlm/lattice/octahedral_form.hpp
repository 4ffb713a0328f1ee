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

#include "dlm/core/linalg.hpp"
#include "dlm/lattice/springs.hpp"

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

// Whether a matched layer over the octahedral form (engine/octahedral_pml.hpp)
// can grow, from the form's symbol alone. A stretch 1/s_a = 1 - eps_a,
// eps_a = d_a / (alpha + i omega), changes the symbol K(k) to first order by
// -sum_a eps_a K'_a, where K'_a counts axis a's differences in each term (the
// D-term's once per D_a, the R-term's twice per rho_a). A mode (omega^2, u)
// then decays iff sum_a d_a E_a >= 0, E_a = u^T K'_a u: on the lattice, the
// condition k_a V_a >= 0 of Becache, Fauqueux & Joly (2003; in the continuum
// E_a = k_a d(omega^2)/dk_a). A layer on axis a damping the others at
// `ratio` of its own (M-PML) holds every mode iff E_a + ratio R_a >= 0,
// R_a = sum_(b != a) E_b, for every mode: ratio >= need[a], the largest
// -E_a / R_a over the modes with E_a < 0, and ratio <= most[a], the least
// E_a / -R_a over those with R_a < 0 (the damping of the other axes makes
// those grow). A layer with damping on several axes (edges, corners) holds
// where each face's does.
struct MatchedLayerStability {
  std::array<double, 3> need{};    // the least ratio per axis (inf: none holds)
  std::array<double, 3> most{};    // the largest ratio per axis (inf: no bound)
  std::array<double, 3> worst{};   // min E_a / (2 omega^2 m) over the modes (< 0: grows unaided)
  std::array<double, 3> worst_k{}; // where the worst of any axis is (lattice units, |k_a| <= pi)
  double ratio() const;            // the largest need
  double bound() const;            // the least most
  // The ratio the octahedral PML runs at over this medium: 0 where the need
  // is at most kSeparableNeed, else kMultiaxialMargin x the need, up to
  // kMultiaxialMax and bound(); -1 where none of those holds.
  double layer_ratio() const;
};
// Measured (perf/RESULTS.md, "The octahedral PML"; 40^3, 12-site layers on
// every face, 0.9 dt_max, float): the isotropic medium's need is 0.0026 (a
// zone-edge mode) and its separable layers fall for 100 000 steps; tilted
// VTI (need 0.08-0.09) grows unaided and falls at 1.2x its need; Igel's
// triclinic medium falls at 1.2x its need in the paper's order (0.35) and
// grows at 1.0 and 1.5x it in the Voigt order (0.47): the first-order
// condition does not see what makes it grow there (the other axes' damping
// varies across the layer, so the stretched operator is no longer symmetric
// at low frequencies, the more so the larger the ratio), hence the cap.
inline constexpr double kSeparableNeed = 0.01;
inline constexpr double kMultiaxialMargin = 1.2;
inline constexpr double kMultiaxialMax = 0.45;
// Over a grid of `grid`^3 wavevectors in [-pi, pi)^3 (the zone, twice).
MatchedLayerStability matched_layer_stability(const OctahedralForm &f, int grid = 32);
// The symbol K(k) of the form (N/m) at k in lattice units (a wave
// exp(i k . x), x the site's integer coordinates): the dynamical matrix.
Mat3 octahedral_symbol(const OctahedralForm &f, const Vec3 &k);
// At k, per mode (ascending eigenvalue lambda of K, N/m): E_a / (2 lambda)
// for each axis (row: mode), which tends to n_a V_a / v (phase direction n,
// group velocity V, phase velocity v) as k -> 0.
struct LayerModeTerms {
  Vec3 lambda = Vec3::Zero();
  Mat3 e = Mat3::Zero();
};
LayerModeTerms matched_layer_terms(const OctahedralForm &f, const Vec3 &k);

// The 14 sites about an octahedral hole q: its 6 faces q -+ e_x, q -+ e_y,
// q -+ e_z, then its 8 corners q + (sx, sy, sz), sx fastest, -1 first; and
// the same 14 holes about a site.
const std::array<Offset, 14> &octahedral_neighbours();

} // namespace dlm
