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
// psi <- b psi + c q (engine/perfectly_matched.hpp's Stretch); the profiles
// are separable (one table per axis), so it is matched: no multi-axial term.
//
// The layers are cut into boxes by which axes they damp (6 faces, 12 edges,
// 8 corners: OctahedralBox). Each box holds the holes its sites read (those
// of two boxes' common rows computed by both, to the bit) and its own memory
// (9 scalars per damped axis at each hole and at each site). Two passes per
// step after the interior kernel (any family), each over the boxes' rows:
//   1. holes: the 14 sites about each hole give D_a u, rho_a u, stretched on
//      the box's axes; the stretch's change of W_a = sum_b G_ab D~_b u and
//      of Z_a = sum_b +-B_ab (rho~_a - rho~_b), and on the damped axes the
//      whole W~_a, Z~_a, are written per hole;
//   2. sites: the 14 holes about each site give the change of D_a^T W_a and
//      rho_a^T Z_a, with the outer stretch on the box's axes: f~ - f, which,
//      times dt^2 / m, is added to u(t+dt). Where every memory variable is
//      zero it adds zero, to the bit.
// The host family streams each box plane by plane, a team per box, the
// holes' values in a ring of 4 planes that stays in cache, and loops over a
// row's slots (or a line's sites) as the vector loop; the portable one runs
// a thread per slot, the holes' values in memory. Cost model and targets:
// docs/design/octahedral_pml.md.
//
// Where the medium makes a matched layer grow (Becache, Fauqueux & Joly
// 2003: a mode whose group velocity enters the layer while its phase leaves
// it), PmlProfile::multiaxial > 0 damps every axis in every box (M-PML), at
// the ratio octahedral_multiaxial_ratio (lattice/octahedral_form.hpp) finds
// from the lattice's own symbol.
//
// Limits of this form (PmlUnavailable, so the engine runs the positive form
// or the sponge instead, and says why): one uniform medium over the grid,
// isotropic unless multi-axial, no free surface, one process.
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/kernel_family.hpp"
#include "dlm/engine/layer_passes.hpp"
#include "dlm/engine/perfectly_matched.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/site_medium.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace dlm {

inline constexpr int kOctahedralNear = 14; // sites about a hole, holes about a site

// One box of the layers: its site rows (i, j) and, per row parity, its row
// slots m; the rows and slots (of the site q - e_z) of the holes its sites
// read; the axes it damps; where its memory and hole values start.
// A box that damps z is a few slots deep along z, the layout's fastest axis,
// so the host family runs it by lines along y or x, whichever is longer
// (same-parity sites, every second j or i), and its memory is stored with
// those lines contiguous: ((I nm + M) 2 + (J & 1)) njh + (J >> 1), or the
// same with I and J swapped. Other boxes store rows along z: (I nj + J) nm + M,
// or (J ni + I) nm + M, in the order of the host family's planes (`stream`).
// (I, J, M: the point's place in the box.)
struct OctahedralBox {
  int i0 = 0, i1 = -1, j0 = 0, j1 = -1; // site rows, inclusive
  int ms[2][2] = {{0, -1}, {0, -1}};    // [parity][lo, hi] site slots
  int mh[2][2] = {{0, -1}, {0, -1}};    // [parity][lo, hi] hole slots (of q - e_z)
  int mask = 0;                         // axes with memory: bit a
  // Multi-axial layers (M-PML): every axis is damped (mask 7) and its
  // stretch depends on the depths along the box's own layer axes (`own`),
  // read from a table at bc[mt + 2 (a mcount + sum_c (x_c - mlo[c]) mst[c])];
  // multi is 16 then (the passes' template bit), else 0 and the stretch of
  // axis a depends on x_a alone.
  int own = 0, multi = 0, mcount = 0;
  int mlo[3] = {0, 0, 0}, mst[3] = {0, 0, 0};
  long mt = 0;
  int nj = 0, nm = 0, m0 = 0;              // site rows along j, slots, first slot
  int hj = 0, hm = 0, hm0 = 0;             // holes: the same, from (i0-1, j0-1)
  long n_site = 0, n_hole = 0;             // local points (with the lines' padding)
  long site_mem = 0, hole_mem = 0, wz = 0; // offsets (scalars) into the arrays
  // A box run by lines reads u from a copy of its slab (i0-2..i1+2,
  // j0-2..j1+2, slots hm0..hm0+hm) in the lines' layout, so that the 14
  // sites about a line of holes are lines too: n_slab points per component,
  // a ring of 4 planes (the holes of plane c read planes c - 1 .. c + 1).
  int sI = 0, sJ = 0, sM = 0;
  long slab = 0, n_slab = 0;
  // The host family streams a box plane by plane (planes of constant i, or
  // of constant j where the box is thinner in j: its lines then run along
  // i), the sites of plane c right after the holes of plane c + 1: the holes'
  // values then live in a ring of 4 planes (ring_plane points each, at
  // `ring`), read back from cache, never from memory.
  int stream = 0; // 0: planes of constant i (lines along j); 1: of constant j (lines along i)
  int ring_plane = 0;
  long ring = 0;
  KOKKOS_INLINE_FUNCTION static constexpr bool by_lines(int mask) { return (mask & 4) != 0; }
  KOKKOS_INLINE_FUNCTION static int local(int mask, int stream, int I, int J, int M, int nI, int nJ,
                                          int nM) {
    if (by_lines(mask))
      return stream ? ((J * nM + M) * 2 + (I & 1)) * ((nI + 1) / 2) + (I >> 1)
                    : ((I * nM + M) * 2 + (J & 1)) * ((nJ + 1) / 2) + (J >> 1);
    return stream ? (J * nI + I) * nM + M : (I * nJ + J) * nM + M;
  }
  KOKKOS_INLINE_FUNCTION int site_local(int i, int j, int m) const {
    return local(mask, stream, i - i0, j - j0, m - m0, i1 - i0 + 1, nj, nm);
  }
  KOKKOS_INLINE_FUNCTION int hole_local(int i, int j, int m) const {
    return local(mask, stream, i - i0 + 1, j - j0 + 1, m - hm0, i1 - i0 + 3, hj, hm);
  }
  KOKKOS_INLINE_FUNCTION int slab_local(int i, int j, int m) const {
    const int I = i - i0 + 2, J = j - j0 + 2;
    return stream ? local(4, 1, I, J & 3, m - hm0, sI, 0, sM)
                  : local(4, 0, I & 3, J, m - hm0, 0, sJ, sM);
  }
  // A hole's place in the ring (host family): its plane modulo 4, then its
  // place in the plane.
  KOKKOS_INLINE_FUNCTION int ring_local(int i, int j, int m) const {
    const int I = i - i0 + 1, J = j - j0 + 1, M = m - hm0;
    return stream ? (J & 3) * ring_plane + local(mask, 1, I, 0, M, i1 - i0 + 3, 0, hm)
                  : (I & 3) * ring_plane + local(mask, 0, 0, J, M, 0, hj, hm);
  }
  // The components of the holes' values: dW, dZ, then W~, Z~ per damped axis.
  KOKKOS_INLINE_FUNCTION static constexpr int hole_values(int mask) {
    return 18 + 6 * ((mask & 1) + ((mask >> 1) & 1) + ((mask >> 2) & 1));
  }
};

namespace octahedral {
// Which coefficients a hole reads: all, or (O: an orthotropic medium aligned
// with the axes, isotropic ones among them) only those that can be nonzero
// there: G_aa diagonal, G_ab (a != b) at (a, b) and (b, a), B diagonal. The
// passes' fully unrolled loops fold these to constants; the tables' builder
// checks the medium against them.
KOKKOS_INLINE_FUNCTION constexpr bool g_used(bool O, int a, int b, int r, int c) {
  return !O || (a == b ? r == c : (r == a && c == b) || (r == b && c == a));
}
KOKKOS_INLINE_FUNCTION constexpr bool b_used(bool O, int r, int c) { return !O || r == c; }
} // namespace octahedral

// Built once on the host (double), read by the passes.
template <class Scalar> struct OctahedralPmlTables {
  FccLayout L;
  std::vector<OctahedralBox> boxes;
  std::vector<int> hole_rows, site_rows; // (box, i, j) per row: the portable family
  std::vector<int> host_order;           // the boxes, largest first: the host family
  long slab = 0;                         // scalars in the slabs (host family)
  long ring = 0;                         // scalars in the rings (host family)
  std::vector<Scalar> bc; // [axis][coordinate + 2][b, c], then the boxes' multi-axial tables
  int bc_stride = 0;      // coordinates per axis (largest n + 4)
  long hole_mem = 0, site_mem = 0, wz = 0; // wz: the holes' values (portable family)
  int hole_off[2][kOctahedralNear]{};      // from q - e_z to the 14 sites, per row parity
  double dt2 = 0;
  std::array<double, 81> G{}; // G[a][b] (3x3, row-major) / m
  std::array<double, 27> B{}; // B[pair] / m
  // G and B zero outside the pattern of an orthotropic medium aligned with
  // the axes (isotropic ones among them): the holes then read only that.
  bool ortho = false;
  double need = 0;       // the least multi-axial ratio that holds the medium
  double multiaxial = 0; // the ratio the layers run at
};

// PmlProfile::multiaxial for "from the medium": the lattice's
// MatchedLayerStability::layer_ratio (lattice/octahedral_form.hpp), and
// PmlUnavailable where none holds.
inline constexpr double kMultiaxialFromMedium = -1.0;

// Throws PmlUnavailable where this form cannot run (see above).
template <class Scalar>
OctahedralPmlTables<Scalar> build_octahedral_pml(const SiteMedium &med, double dt,
                                                 const PmlProfile &p);
extern template OctahedralPmlTables<float> build_octahedral_pml(const SiteMedium &, double,
                                                                const PmlProfile &);
extern template OctahedralPmlTables<double> build_octahedral_pml(const SiteMedium &, double,
                                                                 const PmlProfile &);

// The point functions must inline into the host rows' vector loop.
#if defined(__GNUC__) && !defined(KOKKOS_ENABLE_CUDA)
#define DLM_OCTAHEDRAL_POINT KOKKOS_INLINE_FUNCTION __attribute__((always_inline))
#else
#define DLM_OCTAHEDRAL_POINT KOKKOS_FORCEINLINE_FUNCTION
#endif

// The local offsets of a site's 14 holes (the same along a row or a line).
struct HoleDeltas {
  int d[kOctahedralNear];
};

struct BoxStreamTag {};
struct HolePointTag {};
struct SitePointTag {};

// Both passes, per row or line (host family) or per slot (portable family);
// each point's arithmetic is written once (hole_point, site_point). A point
// is given its index in u, its local index in the box and its coordinates
// (k: of the hole, or of the site); a site also the local offsets of its 14
// holes, the same along a row or a line.
template <class Scalar, class Mem> struct OctahedralPasses {
  using CV = Kokkos::View<const Scalar *, Mem>;
  using V = Kokkos::View<Scalar *, Mem>;
  FccLayout L;
  CV ux, uy, uz;
  V px, py, pz;
  Kokkos::View<const OctahedralBox *, Mem> boxes;
  Kokkos::View<const int *, Mem> hole_rows, site_rows, host_order;
  Kokkos::View<const HoleDeltas *, Mem> site_deltas; // [box][parity][line parity] (portable)
  CV bc;
  int bc_stride = 0;
  V hole_psi, site_psi, wz, slab, ring; // slab: x, y, z per box
  Scalar dt2 = 0;
  int ortho = 0; // 8 where G and B have the orthotropic pattern (OctahedralPmlTables)
  int hole_off[2][kOctahedralNear];
  Scalar G[81], B[27];

  // A hole reads its 14 sites at x[r0 + off[t]] (u, or a box's slab) and
  // writes its values at w[c * n] (c: the component); a site reads its
  // holes' values at w[c * n + h0 + hd.d[t]].
  template <int DO> // DO: the damped axes, + 8 for the orthotropic coefficients only
  DLM_OCTAHEDRAL_POINT void hole_point(const OctahedralBox &b, const Scalar *x, const Scalar *y,
                                       const Scalar *z, int r0, const int *off, int h, Scalar *w,
                                       long n, int i, int j, int k) const;
  template <int D>
  DLM_OCTAHEDRAL_POINT void site_point(const OctahedralBox &b, int s0, int ls, const Scalar *w,
                                       long n, int h0, int i, int j, int k,
                                       const HoleDeltas &hd) const;
  // The offsets of the 14 holes' values about site (i, j, m) of parity p:
  // in the box's values (portable family) or in its ring (host family).
  template <bool Ring>
  KOKKOS_INLINE_FUNCTION static HoleDeltas hole_deltas(const OctahedralBox &b, int i, int j, int m,
                                                       int p);
  template <int DO> void hole_row(const OctahedralBox &b, int i, int j, int p) const;
  template <int D> void site_row(const OctahedralBox &b, int i, int j, int p) const;
  // Lines in plane c (of i, or of j: OctahedralBox::stream).
  template <int DO> void hole_line(const OctahedralBox &b, int c, int m, int p) const;
  template <int D> void site_line(const OctahedralBox &b, int c, int m, int p) const;
  void slab_line(const OctahedralBox &b, int c, int m, int half) const;
  template <int DO, class Team> void stream_box(const Team &team, const OctahedralBox &b) const;
  KOKKOS_INLINE_FUNCTION void operator()(HolePointTag, int r, int mm) const;
  KOKKOS_INLINE_FUNCTION void operator()(SitePointTag, int r, int mm) const;
  template <class Team> void operator()(BoxStreamTag, const Team &team) const;
};

template <class Scalar, class Space> class OctahedralPml : public LayerPasses<Scalar, Space> {
public:
  using Mem = typename Space::memory_space;
  using Field = typename LayerPasses<Scalar, Space>::Field;

  // family: Host streams boxes (host spaces only), Portable runs over slots.
  // threads_per_box: the host family's team size (0: a thread per box, more
  // where the space has more threads than 6 boxes, the faces, can use).
  OctahedralPml(const OctahedralPmlTables<Scalar> &t, KernelFamily family, int threads_per_box = 0);
  void apply(const Field u[3], const Field next[3]) override;
  // The memory: holes, then sites (each box's, in box order).
  std::vector<Scalar> memory() const override;
  std::size_t memory_size() const override { return k_.hole_psi.extent(0) + k_.site_psi.extent(0); }
  void set_memory(const std::vector<Scalar> &m) override;

private:
  using BoxPolicy = Kokkos::TeamPolicy<Space, BoxStreamTag, Kokkos::Schedule<Kokkos::Dynamic>>;
  OctahedralPasses<Scalar, Mem> k_;
  KernelFamily family_;
  int slots_ = 0;     // the most slots of any row
  int team_size_ = 1; // threads per box streamed (host family)
};

#define DLM_EXTERN_OCTAHEDRAL_PML(T, S) extern template class OctahedralPml<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_OCTAHEDRAL_PML)
#undef DLM_EXTERN_OCTAHEDRAL_PML

} // namespace dlm
