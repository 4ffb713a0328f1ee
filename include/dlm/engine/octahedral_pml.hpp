// A convolutional PML over the lattice operator written at its octahedral
// holes (lattice/octahedral_form.hpp). There the operator is a staggered
// elastic one, sum_ab D_a^T G_ab D_b, plus an O(k^4) term
// 2 sum_(a<b) R_ab^T B_ab R_ab, and the textbook second-order C-PML applies
// to each difference: D_a -> D_a / s_a at the holes (inner) and
// D_a^T -> D_a^T / s_a at the sites (outer); the R-term, split by axis as
// rho_a - rho_b, takes 1 / s_a^2 on each rho_a at the holes and on each
// rho_a^T at the sites (two cascaded recursions), as a fourth-order
// operator's coordinate stretch does. With no damping it is the lattice to
// rounding. CFS 1/s = 1 - d / (d + alpha + i omega), recursive convolution
// psi <- b psi + c q (engine/perfectly_matched.hpp's Stretch).
//
// Two passes per step after the interior kernel (any family):
//   1. holes: the 14 sites about each hole give D_a u, rho_a u; stretched
//      where the hole's axis a is damped; W_a = sum_b G_ab D~_b u and
//      Z_a = sum_b +-B_ab (rho~_a - rho~_b) are written per hole;
//   2. sites: the 14 holes about each site give D_a^T W_a and rho_a^T Z_a,
//      stretched where the site's axis a is damped; the force f~ minus the
//      stencil's f is added, times dt^2 / m, to u(t+dt).
// Memory: 9 scalars per damped axis at each hole and at each site (one axis
// in a face layer, two on an edge, three in a corner), in the layers only.
// Cost model and targets: docs/design/octahedral_pml.md.
//
// Limits of this first form (PmlUnavailable, so the engine falls back to
// the sponge with the reason): one uniform medium over the grid, no free
// surface, one process.
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/layer_passes.hpp"
#include "dlm/engine/perfectly_matched.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/medium/site_medium.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace dlm {

inline constexpr int kOctahedralNear = 14; // sites about a hole, holes about a site

// Built once on the host (double), read by the passes.
template <class Scalar> struct OctahedralPmlTables {
  FccLayout L;
  // Holes of pass 1: 2 x the slot of the site q - e_z, plus its row parity.
  std::vector<int> hole_ref;
  int hole_off[2][kOctahedralNear];     // from q - e_z to the 14 sites, per row parity
  std::vector<int> hole_mem;            // [hole][axis]: memory block (9 scalars), -1 undamped
  std::vector<Scalar> hole_b, hole_c;   // [hole][axis]
  std::vector<int> site_slot;           // sites of pass 2: 2 x slot + row parity
  std::vector<int> site_near;           // [site][14]: hole ids (octahedral_neighbours order)
  std::vector<int> site_mem;            // [site][axis]
  std::vector<Scalar> site_b, site_c;   // [site][axis]
  std::vector<double> dt2;              // per site: dt^2 / (1 + sponge g there)
  int hole_blocks = 0, site_blocks = 0; // memory blocks
  std::array<double, 81> G{};           // G[a][b] (3x3, row-major) / m
  std::array<double, 27> B{};           // B[pair] / m
  std::array<double, 162> K{};          // the stencil's K_d / m (f/m = -sum K_d (u_d - u_0))
};

// Throws PmlUnavailable where this form cannot run (see above).
template <class Scalar>
OctahedralPmlTables<Scalar> build_octahedral_pml(const SiteMedium &med, double dt,
                                                 const PmlProfile &p);
extern template OctahedralPmlTables<float> build_octahedral_pml(const SiteMedium &, double,
                                                                const PmlProfile &);
extern template OctahedralPmlTables<double> build_octahedral_pml(const SiteMedium &, double,
                                                                 const PmlProfile &);

// Pass 1 over the holes (one thread per hole).
template <class Scalar, class Mem> struct OctahedralHolePass {
  using CV = Kokkos::View<const Scalar *, Mem>;
  using V = Kokkos::View<Scalar *, Mem>;
  CV ux, uy, uz;
  Kokkos::View<const int *, Mem> ref, mem;
  CV b, c;
  V psi, W, Z;
  int off[2][kOctahedralNear]; // from the site q - e_z to the 14 sites, per row parity
  Scalar G[81], B[27];
  KOKKOS_INLINE_FUNCTION void operator()(int n) const;
};

// Pass 2 over the sites (one thread per site).
template <class Scalar, class Mem> struct OctahedralSitePass {
  using CV = Kokkos::View<const Scalar *, Mem>;
  using V = Kokkos::View<Scalar *, Mem>;
  CV ux, uy, uz;
  V px, py, pz;
  Kokkos::View<const int *, Mem> slot, near, mem;
  CV b, c, W, Z;
  Kokkos::View<const double *, Mem> dt2;
  V psi;
  int off[2][kStencilCount];
  Scalar K[162];
  KOKKOS_INLINE_FUNCTION void operator()(int t) const;
};

template <class Scalar, class Space> class OctahedralPml : public LayerPasses<Scalar, Space> {
public:
  using Mem = typename Space::memory_space;
  using Field = typename LayerPasses<Scalar, Space>::Field;

  explicit OctahedralPml(const OctahedralPmlTables<Scalar> &t);
  void apply(const Field u[3], const Field next[3]) override;
  // The memory: holes, then sites.
  std::vector<Scalar> memory() const override;
  std::size_t memory_size() const override { return hole_.psi.extent(0) + site_.psi.extent(0); }
  void set_memory(const std::vector<Scalar> &m) override;
  int holes() const { return int(hole_.ref.extent(0)); }
  int sites() const { return int(site_.slot.extent(0)); }

private:
  OctahedralHolePass<Scalar, Mem> hole_;
  OctahedralSitePass<Scalar, Mem> site_;
};

#define DLM_EXTERN_OCTAHEDRAL_PML(T, S) extern template class OctahedralPml<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_OCTAHEDRAL_PML)
#undef DLM_EXTERN_OCTAHEDRAL_PML

} // namespace dlm
