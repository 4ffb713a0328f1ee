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
// Differences (kept for comparison, perf/RESULTS.md "Absorbing layers"):
//   rho u'' = sum_a d~_a sigma~_a,  sigma~_a = sum_b C_ab d~_b u,
//   d~_a q = d_a q + psi_a,  psi_a^n = b_a psi_a^(n-1) + c_a (d_a q)^n,
// (Komatitsch & Martin 2007, the second-order form; CFS stretching
// 1/s_a = 1 - d_a / (d_a + alpha_a + i omega)), which is
//   f~ - f = sum_a d_a (sum_b C_ab phi_b) + sum_a psi_a[d_a sigma~_a],
// phi_b = psi_b[d_b u]. The derivatives d_a are fourth-order central
// differences: 4/3 of the one over the nearest neighbours with a = +-1 (8 of
// the 12) less 1/3 of the one over the second neighbours at a = +-2. (The
// second-order one alone is 13 % soft at 10 points per wavelength, and the
// layer's echo grew with it.)
// Auxiliary variables (phi, psi) live on the layer sites only. It leaves the
// lattice's K - D C D unstretched, which grows (RESULTS, "Why the C-PML grows").
//
// Host memory only for now (Serial, OpenMP).
#pragma once

#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/linalg.hpp"
#include "dlm/medium/site_medium.hpp"

#include <array>
#include <memory>
#include <stdexcept>
#include <vector>

namespace dlm {

// Why a PML cannot be built here (this build's space, more than one rank, a
// medium of the layers without a positive form): the engine then falls back
// to the sponge when asked to (EngineOptions::pml_fallback_eta_max).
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
enum class PmlForm { Springs, Differences, PositiveSprings };

struct PmlProfile {
  std::array<int, 6> thickness{0, 0, 0, 0, 0, 0}; // sites: x-, x+, y-, y+, z-, z+
  double d0 = 0;                                  // damping at the outer edge (1/s)
  double alpha_max = 0;                           // CFS shift at the inner edge (1/s)
  double alpha_floor = 0; // the shift at the outer edge, as a fraction of alpha_max
  PmlForm form = PmlForm::PositiveSprings;
  double multiaxial = 0.0; // Springs: the other axes' damping in a layer, over its own
  int order = 4;           // Differences: their order, 4 or 2 (perf/RESULTS.md, "Absorbing layers")
  std::array<bool, 3> periodic{false, false, false};
  bool free_surface = false; // a truncated lattice at k = 0 (springs cut, half masses)
  // d0 for a theoretical reflection R over T sites at speed v (profile (d/T)^2).
  static double damping_for(double R, double v, int T, double a);
};

template <class Scalar> class PerfectlyMatchedLayer {
public:
  // The medium's springs and masses come from med (its layout is L).
  PerfectlyMatchedLayer(const SiteMedium &med, double dt, const PmlProfile &p);
  ~PerfectlyMatchedLayer();

  // Adds dt^2 (f~ - f)/m to next (u(t+dt) written by the interior kernel) at
  // the layer sites and advances the memory variables; u is u(t), halo filled.
  void apply(const Scalar *ux, const Scalar *uy, const Scalar *uz, Scalar *px, Scalar *py,
             Scalar *pz);
  std::size_t layer_sites() const;
  // Sites whose auxiliary variables or scratch the layer keeps.
  std::size_t region_sites() const;
  // The memory variables (recursive convolutions), all of them, in a fixed
  // order: what a checkpoint keeps to continue bit for bit.
  std::vector<Scalar> memory() const;
  void set_memory(const std::vector<Scalar> &m); // std::invalid_argument if the size differs

private:
  struct StretchedSprings; // the Springs form (perfectly_matched.cpp)
  std::unique_ptr<StretchedSprings> springs_;
  void build_differences(const SiteMedium &med, double dt, const PmlProfile &p);
  void apply_differences(const Scalar *ux, const Scalar *uy, const Scalar *uz, Scalar *px,
                         Scalar *py, Scalar *pz);
  struct Site {
    int slot;   // padded index
    int parity; // row parity
    float b[3]; // per axis: psi <- b psi + c dq (b = 1, c = 0: not stretched)
    float c[3];
    bool stretched; // any axis
  };
  FccLayout L_;
  std::vector<Site> region_;   // layer sites first, then the margin ring
  std::vector<int> layer_;     // region ids of the layer sites
  std::vector<int> region_of_; // padded slot -> region id or -1
  std::vector<double> C_;      // per region site: the 3x3 blocks C_ab (81)
  std::vector<double> inv_m_dt2_;
  // Memory: phi (3 axes x 3 components) and psi (3 x 3) per layer site.
  std::vector<Scalar> phi_, psi_;
  // Scratch per region site: sigma~_a (9) and sum_b C_ab phi_b (9).
  std::vector<double> sig_, dsig_;
  double inv_8a_ = 0;
  // Difference weights in units of 1/(8a): per nearest-neighbour pair, and
  // for the second-neighbour pair (fourth order: 4/3 and -2/3; second: 1, 0).
  double w_near_ = 4.0 / 3, w_far_ = -2.0 / 3;
  int nb_off_[2][3][2][4]; // [parity][axis][side][4 neighbours]: offsets
  int nb2_off_[2][3][2];   // [parity][axis][side]: the second neighbour
};

} // namespace dlm
