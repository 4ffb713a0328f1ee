// A convolutional perfectly matched layer (C-PML) for the lattice, as an
// extra pass over the layer sites after the interior kernel (any family): the
// lattice's own force stays the interior operator everywhere, and in the
// layers the pass adds the difference between a complex-stretched operator
// and the plain one. Two forms (PmlForm):
//
// Springs: the lattice's own springs, stretched (PositiveSprings, the default, the same over a
// positive form). Every spring's stretch is a sum over its arms (nearest-neighbour bonds from its
// pivot) of s_l . (u_l - u_0), and each arm's difference is split exactly into one part per axis it
// spans: for an arm r = s_p e_p + s_q e_q, through the two non-sites A = s_p e_p and B = s_q e_q
// (each the mean of its 6 face neighbours),
//   D_p = (Delta + X) / 2,  D_q = (Delta - X) / 2,  X = u_A - u_B,
// so that D_p + D_q = Delta whatever X is: with no stretching the layer is
// the lattice itself, and nothing is left bare. At long waves D_a = r_a d_a u.
// The stretched force is
//   f~_t = -sum_a (1/s_a(t)) sum_springs c delta~ d(delta_a)/du_t,
//   delta~ = sum_l s_l . sum_a D_a / s_a(arm),
// the second-order C-PML form rho u'' = sum_a (1/s_a) d_a sigma~_a with CFS
// 1/s_a = 1 - d_a / (d_a + alpha_a + i omega) as recursive convolutions: the
// inner stretch at each arm's midpoint, the outer one at the site. Memory:
// 2 x 3 per arm (6 per site) and 3 x 3 per site, in the layers only.
// Over the lattice's own springs (PmlForm::Springs) it grows; over a
// positive per-site form (PositiveSprings, the default, below) it does not.
// Limits (perf/RESULTS.md, "The stretched-spring PML"): the form is not
// symmetric, and the lattice's hexagonal angles have negative stiffness, so
// a stretch need not keep it positive; a box with layers on all faces grows
// after some 1000 steps (isotropic) or at once (Igel). With the outer 1/s_a
// at the arms too it is symmetric but reflects 1-12 %: that is not a PML
// (d_a (1/s_a) sigma is not (1/s_a) d_a sigma). `multiaxial` > 0 damps the
// other axes too (M-PML, Meza-Fajardo & Papageorgiou 2008).
//
// This file builds the layer's tables once, on the host, in double; the
// passes that read them each step are Kokkos kernels for every backend
// (engine/pml_passes.hpp).
#pragma once

#include "dlm/core/linalg.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/lattice/lattice.hpp"
#include "dlm/lattice/site_medium.hpp"
#include "dlm/parallel/decomposition.hpp"

#include <array>
#include <optional>
#include <stdexcept>
#include <vector>

namespace dlm {

// Why a PML cannot be built here (this build's space, more than one rank, a
// medium of the layers without a positive form): the engine then falls back
// to the sponge when asked to (PmlOptions::fallback_eta_max).
struct PmlUnavailable : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// PositiveSprings: the Springs form over the eigenvectors of a positive
// per-site form of the lattice (lattice/positive_form.hpp) instead of its
// springs, some of which have negative stiffness; one uniform medium in the
// layers and the 3 sites inside them (else PmlUnavailable: the null form
// cancels only summed with one weight); on a free surface the surface
// plane keeps the lattice's own (weighted) springs (perf/RESULTS.md, "A
// positive per-site form").
// Octahedral: the lattice operator at its octahedral holes, stretched as a
// textbook C-PML (engine/octahedral_pml.hpp, its own tables and passes).
enum class PmlForm { Springs, PositiveSprings, Octahedral };

// How far beyond a box of sites the passes reach for the corrections of the
// box's sites: a site reads Y at arm owners up to 2 away, which read W at
// pivots up to 3 away, which read arm differences up to 4 away. Those arms'
// far ends (2 further) do not reach back into the box's corrections: the box
// reads u no further than 4 beyond it (test_pml "a rank's PML window ...",
// which leaves the window's halo rows zero), so the window's positions and
// the displacement the ranks exchange both reach 4.
inline constexpr int kPmlReach = 4;

// A decomposed run's share of the layers: the corrections of the sites of
// the rank's box `own` of the whole grid `grid` (written to slots of own's
// layout), computed from the displacement and medium over `window`, own
// widened by kPmlReach on its split axes (the layout of the medium given to
// build_pml and of the displacement the passes read). Every rank computes the
// positions of the window redundantly, so no pass needs a message.
struct PmlWindow {
  std::array<int, 3> grid{0, 0, 0};
  Box own, window;
  bool split(int a) const { return own.points[a] != grid[a]; }
  static Box widen(const Box &own, const std::array<int, 3> &grid) {
    Box w = own;
    for (int a = 0; a < 2; ++a)
      if (own.points[a] != grid[a]) { // as split(a)
        w.origin[a] -= kPmlReach;
        w.points[a] += 2 * kPmlReach;
      }
    return w;
  }
};

struct PmlProfile {
  std::array<int, 6> thickness{0, 0, 0, 0, 0, 0}; // sites: x-, x+, y-, y+, z-, z+
  double d0 = 0;                                  // damping at the outer edge (1/s)
  double alpha_max = 0;                           // CFS shift at the inner edge (1/s)
  double alpha_floor = 0; // the shift at the outer edge, as a fraction of alpha_max
  double power = 2;       // damping profile d0 (depth / T)^power
  PmlForm form = PmlForm::PositiveSprings;
  double multiaxial = 0.0; // the other axes' damping in a layer, over its own
  double surface_multiaxial =
      0.0; // the least ratio within a side layer's thickness of a free surface
  std::array<bool, 3> periodic{false, false, false};
  bool free_surface = false; // a truncated lattice at k = 0 (springs cut, half masses)
  bool anisotropic = false;  // allow an anisotropic medium in the layers (else PmlUnavailable)
  std::optional<PmlWindow> window; // unset: one process, the medium's layout is the grid
  // d0 for a theoretical reflection R over T sites at speed v (profile (d/T)^power).
  static double damping_for(double R, double v, int T, double a, double power = 2);
};

// What the stretching of one axis does at one place: psi <- b psi + c q,
// the CFS recursive convolution for 1/s = 1 - d / (d + alpha + i omega).
struct Stretch {
  float b = 1, c = 0;
  bool on() const { return c != 0; }
};
// Depth into axis ax's layer of a point at coordinate x (0 outside, 1 at the
// outer edge and beyond), on a grid of n points along it.
double layer_depth(const PmlProfile &p, int ax, int n, double x);
// The stretch at squared damping depth f2 (d = d0 f2) and depth F for the
// shift (alpha_max at the inner edge, alpha_floor x alpha_max at the outer).
Stretch cfs_stretch(const PmlProfile &p, double f2, double F, double dt);
// Axis ax's stretch at a point `depth` (per axis, layer_depth) into the
// layers, multi-axial (M-PML, Meza-Fajardo & Papageorgiou 2008): each axis's
// layer also damps the others at `ratio` of its own damping, the shift
// following the deepest.
Stretch multiaxial_stretch(const PmlProfile &p, const double depth[3], int ax, double ratio,
                           double dt);

// The 6 nearest-neighbour directions an arm owner holds; the other 6 arms at
// a site are these, reversed, held by the site at the other end.
inline constexpr int kArmDirs = 6;
// The 19 points about a position a pass reads: itself, then stencil_offsets().
inline constexpr int kPmlPoints = 1 + kStencilCount;

// The fixed geometry of the passes, as indices into the 19 points about a
// position (small enough to travel by value into a kernel).
struct PmlGeometry {
  int end[kArmDirs];              // an arm's far end
  int back[kArmDirs];             // the owner of the arm that ends at the position
  int xp[kArmDirs][8];            // the X sites of the split: 4 counted +1/6, then 4 -1/6
  int owner_point[kNearestCount]; // slot l (towards nearest_offsets()[l]): its arm's owner
  int dir[kNearestCount], sign[kNearestCount];
  int slot_of[kArmDirs][2]; // [dir][owned by the position]: the slot
};

// Per (arm direction, owner point about the receiving site): the weight of
// u_t in D_a per axis, merged so that one read of Y serves every axis.
struct PmlArmTerm {
  int dir, owner_point;
  double w[3];
};

// A spring of a position's own list (a row no shared matrix holds): its arms
// as arm-difference slots and directions.
struct PmlSpring {
  int arms;
  int j[kNearestCount]; // 3 x the slot
  double s[kNearestCount][3];
};

// What the four passes read each step (engine/pml_passes.hpp), built once on
// the host. Positions are sorted by their distance from the layers: the
// first n_springs carry forms, n_cotangents cotangents, all n_arms arms.
template <class Scalar> struct PmlTables {
  PmlGeometry geometry{};
  int n_arms = 0, n_springs = 0, n_cotangents = 0;
  std::vector<int> near_slot;           // n_arms x kPmlPoints: padded slot, -1 outside the grid
  std::vector<int> near_id;             // n_springs x kPmlPoints: position id, -1 none
  std::vector<char> arms_stretched;     // per position: any of its arms
  std::vector<float> arm_b, arm_c;      // [position][dir][p or q]: psi <- b psi + c D
  std::vector<Scalar> shared;           // 36 x 36 matrices, column-major (symmetric)
  std::vector<int> form_of;             // per position with springs: shared matrix or -1
  std::vector<Scalar> form_scale_of;    // its scale
  std::vector<int> own_ptr, own_spring; // else its own springs (CSR into springs)
  std::vector<double> own_c;
  std::vector<PmlSpring> springs;
  std::vector<PmlArmTerm> arm_terms;
  std::vector<int> corrected;        // positions the force difference reaches
  std::vector<int> corrected_slot;   // their slots in the engine's fields (own's layout)
  std::vector<float> site_b, site_c; // per corrected position, per axis
  std::vector<double> dt2_over_m;
  // The layers' one medium (PositiveSprings; empty if no position here has
  // springs): the ranks of a decomposed run check that they all saw the same.
  std::vector<double> layer_medium;
  // Per position with arms: (band, i, j, k) in the whole grid, one process's
  // order of positions, and whether this box holds it (a window's other
  // positions are its neighbours'); what a checkpoint's memory is keyed by.
  std::vector<std::array<int, 4>> arm_key;
  std::vector<char> arm_owned;
};

// The tables of a PML over medium med for time step dt (PmlUnavailable where
// it cannot be built, std::invalid_argument for a bad profile).
template <class Scalar>
PmlTables<Scalar> build_pml(const SiteMedium &med, double dt, const PmlProfile &p);

extern template PmlTables<float> build_pml(const SiteMedium &, double, const PmlProfile &);
extern template PmlTables<double> build_pml(const SiteMedium &, double, const PmlProfile &);

} // namespace dlm
