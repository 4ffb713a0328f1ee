// A convolutional perfectly matched layer (C-PML) for the lattice, as an
// extra pass over the layer sites after the interior kernel (any family): the
// lattice's own force stays the interior operator everywhere, and in the
// layers the pass adds the difference between the complex-stretched elastic
// operator and the plain one,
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
// Auxiliary variables (phi, psi) live on the layer sites only.
//
// Host memory only for now (Serial, OpenMP); no Kokkos here.
#pragma once

#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/linalg.hpp"

#include <array>
#include <functional>
#include <vector>

namespace dlm {

struct PmlProfile {
  std::array<int, 6> thickness{0, 0, 0, 0, 0, 0}; // sites: x-, x+, y-, y+, z-, z+
  double d0 = 0;                                  // damping at the outer edge (1/s)
  double alpha_max = 0;                           // CFS shift at the inner edge (1/s)
  double alpha_floor = 0; // the shift at the outer edge, as a fraction of alpha_max
  int order = 4;          // of the differences: 4 or 2 (perf/RESULTS.md, "Absorbing layers")
  std::array<bool, 3> periodic{false, false, false};
  // d0 for a theoretical reflection R over T sites at speed v (profile (d/T)^2).
  static double damping_for(double R, double v, int T, double a);
};

template <class Scalar> class PerfectlyMatchedLayer {
public:
  // C(s): the 6x6 stiffness (standard Voigt) of the medium at padded slot s;
  // mass(s) its mass. Called for the layer sites and a ring of one site.
  PerfectlyMatchedLayer(const FccLayout &L, double spacing, double dt, const PmlProfile &p,
                        const std::function<Mat6(int)> &C, const std::function<double(int)> &mass);

  // Adds dt^2 (f~ - f)/m to next (u(t+dt) written by the interior kernel) at
  // the layer sites and advances the memory variables; u is u(t), halo filled.
  void apply(const Scalar *ux, const Scalar *uy, const Scalar *uz, Scalar *px, Scalar *py,
             Scalar *pz);
  std::size_t layer_sites() const { return layer_.size(); }
  std::size_t region_sites() const { return region_.size(); }

private:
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
