// The time-stepping kernels: the 18-neighbour force gather fused with the
// Verlet update u(t+dt) = 2u(t) - u(t-dt) + dt^2 f/m (paper eq. 32).
//
// Two kernel families, both Kokkos parallel_for over the interior FCC sites
// (an MDRange over i, j, m; m is contiguous in memory):
//   StencilStep  uniform medium: f = -sum_d K_d (u_d - u_0), the homogeneous
//                operator collapsed into 18 fixed 3x3 blocks (K_d / m).
//   SpringStep   any medium: every spring the site belongs to, including
//                angles pivoted at its neighbours (paper eqs. 3-4), gathered
//                at the site itself (no atomics). Its coefficients come from
//                a Coef policy (UniformCoef, ScaledCoef, IndexedCoef, FullCoef).
// Heterogeneity: a spring takes ONE coefficient, so the operator stays
// symmetric and every spring stays translation and rotation invariant:
//   angles take the coefficients of their pivot, bonds the mean of the
//   coefficients of their two ends.
// Each functor has two tag-dispatched modes: StepTag (fused update) and
// AccelTag (acceleration only, written out for the energy).
#pragma once

#include "dlm/gather_table.hpp" // generated at build time (src/gather_table_gen.cpp)
#include "dlm/owner_terms.hpp"
#include "dlm/springs.hpp"
#include "dlm/state.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

namespace dlm {

struct StepTag {};
struct AccelTag {};
struct EnergyTag {}; // spring energy of the springs each site owns (reduction)

template <class Scalar, class Space> struct Fields {
  using View = Kokkos::View<Scalar *, Kokkos::LayoutRight, typename Space::memory_space>;
  using ConstView = Kokkos::View<const Scalar *, Kokkos::LayoutRight, typename Space::memory_space>;
};

// Absorbing layers: m u'' + m eta u' = f, central differences:
// u+ = (2u - (1 - g) u- + dt^2 f/m) / (1 + g), g = eta dt / 2 >= 0 (stable).
template <class Scalar, class Space> struct Damping {
  typename Fields<Scalar, Space>::ConstView g; // empty: no damping anywhere
  KOKKOS_INLINE_FUNCTION Scalar at(int s) const { return g.extent(0) ? g(s) : Scalar(0); }
};

// ---- coefficient policies -------------------------------------------------
template <class Scalar, class Space> struct UniformCoef {
  Scalar c[kCoefficientCount];
  Scalar inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int) const { return c[g]; }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int, int) const { return c[g]; }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int) const { return inv_mass_; }
};

// The paper's C(x) = s(x) C_base: one scalar per particle (and its mass).
template <class Scalar, class Space> struct ScaledCoef {
  Scalar c[kCoefficientCount];
  typename Fields<Scalar, Space>::ConstView scale, inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return c[g] * scale(p); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return c[g] * Scalar(0.5) * (scale(p) + scale(q));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return inv_mass_(s); }
};

// A small integer per particle into a table of coefficient sets.
template <class Scalar, class Space> struct IndexedCoef {
  Kokkos::View<const Scalar **, Kokkos::LayoutRight, typename Space::memory_space> table; // [n][21]
  typename Fields<Scalar, Space>::ConstView table_inv_mass;                               // [n]
  Kokkos::View<const std::uint8_t *, typename Space::memory_space> index;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return table(index(p), g); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return Scalar(0.5) * (table(index(p), g) + table(index(q), g));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return table_inv_mass(index(s)); }
};

// 21 coefficients per particle, [21][sites] so that a group is contiguous.
template <class Scalar, class Space> struct FullCoef {
  Kokkos::View<const Scalar **, Kokkos::LayoutRight, typename Space::memory_space> c; // [21][n]
  typename Fields<Scalar, Space>::ConstView inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return c(g, p); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return Scalar(0.5) * (c(g, p) + c(g, q));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return inv_mass_(s); }
};

// One (spring, role) pair seen from the site that receives the force.
template <class Scalar> struct GatherEntry {
  int sites;      // 2 (bond) or 3 (angle)
  int role;       // which of the spring's sites the receiving site is
  int group;      // coefficient group
  int off[2][3];  // compact offset from the receiver to each spring site, per row parity
  Scalar s[3][3]; // s vectors of the spring's sites
};

template <class Scalar, class Space> struct SpringStep {
  using FV = typename Fields<Scalar, Space>::View;
  using CV = typename Fields<Scalar, Space>::ConstView;
  FccLayout L;
  CV ux, uy, uz;
  FV px, py, pz; // u(t-dt) in, u(t+dt) out (StepTag); acceleration out (AccelTag)
  Kokkos::View<const GatherEntry<Scalar> *, typename Space::memory_space> entries;
  Kokkos::View<const std::uint8_t *, typename Space::memory_space> present; // empty: all
  Damping<Scalar, Space> damping;
  Scalar dt2;
  Scalar a2 = 1; // spacing squared: the host row kernel's table is at spacing 1

  template <class Coef>
  KOKKOS_INLINE_FUNCTION void accel(const Coef &coef, int i, int j, int m, Scalar &ax, Scalar &ay,
                                    Scalar &az) const {
    const int p = FccLayout::parity(i, j);
    const int t = L.index(i, j, m);
    Scalar fx = 0, fy = 0, fz = 0;
    const int ne = int(entries.extent(0));
    for (int e = 0; e < ne; ++e) {
      const GatherEntry<Scalar> &E = entries(e);
      if (present.extent(0)) {
        bool all = true;
        for (int l = 0; l < E.sites; ++l)
          all = all && present(t + E.off[p][l]);
        if (!all)
          continue; // truncated lattice: the spring is not there
      }
      Scalar delta = 0;
      for (int l = 0; l < E.sites; ++l) {
        const int s = t + E.off[p][l];
        delta += E.s[l][0] * ux(s) + E.s[l][1] * uy(s) + E.s[l][2] * uz(s);
      }
      const int owner = t + E.off[p][0];
      const Scalar c =
          E.sites == 2 ? coef.bond(E.group, owner, t + E.off[p][1]) : coef.angle(E.group, owner);
      const Scalar cd = c * delta;
      fx -= cd * E.s[E.role][0];
      fy -= cd * E.s[E.role][1];
      fz -= cd * E.s[E.role][2];
    }
    const Scalar im = coef.inv_mass(t);
    ax = fx * im;
    ay = fy * im;
    az = fz * im;
  }

  // 1/2 c delta^2 summed over the springs this site owns (role 0 entries).
  template <class Coef>
  KOKKOS_INLINE_FUNCTION double owned_energy(const Coef &coef, int i, int j, int m) const {
    const int p = FccLayout::parity(i, j);
    const int t = L.index(i, j, m);
    double e = 0;
    const int ne = int(entries.extent(0));
    for (int n = 0; n < ne; ++n) {
      const GatherEntry<Scalar> &E = entries(n);
      if (E.role != 0)
        continue;
      bool all = true;
      if (present.extent(0))
        for (int l = 0; l < E.sites; ++l)
          all = all && present(t + E.off[p][l]);
      if (!all)
        continue;
      double delta = 0;
      for (int l = 0; l < E.sites; ++l) {
        const int s = t + E.off[p][l];
        delta += double(E.s[l][0]) * ux(s) + double(E.s[l][1]) * uy(s) + double(E.s[l][2]) * uz(s);
      }
      const double c =
          E.sites == 2 ? coef.bond(E.group, t, t + E.off[p][1]) : coef.angle(E.group, t);
      e += 0.5 * c * delta * delta;
    }
    return e;
  }
};

// Binds a coefficient policy to the spring gather.
template <class Scalar, class Space, class Coef> struct SpringKernel {
  SpringStep<Scalar, Space> k;
  Coef coef;
  KOKKOS_INLINE_FUNCTION void operator()(StepTag, int i, int j, int m) const {
    Scalar ax, ay, az;
    k.accel(coef, i, j, m, ax, ay, az);
    const int t = k.L.index(i, j, m);
    const Scalar g = k.damping.at(t), inv = Scalar(1) / (Scalar(1) + g);
    k.px(t) = (Scalar(2) * k.ux(t) - (Scalar(1) - g) * k.px(t) + k.dt2 * ax) * inv;
    k.py(t) = (Scalar(2) * k.uy(t) - (Scalar(1) - g) * k.py(t) + k.dt2 * ay) * inv;
    k.pz(t) = (Scalar(2) * k.uz(t) - (Scalar(1) - g) * k.pz(t) + k.dt2 * az) * inv;
  }
  KOKKOS_INLINE_FUNCTION void operator()(EnergyTag, int i, int j, int m, double &acc) const {
    acc += k.owned_energy(coef, i, j, m);
  }
  KOKKOS_INLINE_FUNCTION void operator()(AccelTag, int i, int j, int m) const {
    Scalar ax, ay, az;
    k.accel(coef, i, j, m, ax, ay, az);
    const int t = k.L.index(i, j, m);
    k.px(t) = ax;
    k.py(t) = ay;
    k.pz(t) = az;
  }
};

// Host vectors for the row kernels: GCC/Clang vector extensions of 32 bytes
// (one AVX2 register); unaligned loads go through memcpy.
template <class Scalar> struct HostVector {
  typedef Scalar type __attribute__((vector_size(32)));
  static constexpr int lanes = 32 / int(sizeof(Scalar));
};
template <class Scalar> inline typename HostVector<Scalar>::type vload(const Scalar *p) {
  typename HostVector<Scalar>::type v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}

// A spring's coefficient over the lanes of a vector of receiving sites (a:
// the owner, b: a bond's other end), per coefficient policy; the generic form
// fills the lanes one by one (IndexedCoef: a table lookup per lane).
template <class Scalar, class Coef>
inline typename HostVector<Scalar>::type angle_lanes(const Coef &coef, int g, int a) {
  typename HostVector<Scalar>::type v;
  for (int l = 0; l < HostVector<Scalar>::lanes; ++l)
    v[l] = coef.angle(g, a + l);
  return v;
}
template <class Scalar, class Coef>
inline typename HostVector<Scalar>::type bond_lanes(const Coef &coef, int g, int a, int b) {
  typename HostVector<Scalar>::type v;
  for (int l = 0; l < HostVector<Scalar>::lanes; ++l)
    v[l] = coef.bond(g, a + l, b + l);
  return v;
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type angle_lanes(const UniformCoef<Scalar, Space> &coef, int g,
                                                     int) {
  return typename HostVector<Scalar>::type{} + coef.c[g];
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type bond_lanes(const UniformCoef<Scalar, Space> &coef, int g,
                                                    int, int) {
  return typename HostVector<Scalar>::type{} + coef.c[g];
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type angle_lanes(const ScaledCoef<Scalar, Space> &coef, int g,
                                                     int a) {
  return coef.c[g] * vload(coef.scale.data() + a);
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type bond_lanes(const ScaledCoef<Scalar, Space> &coef, int g,
                                                    int a, int b) {
  const Scalar *s = coef.scale.data();
  return (Scalar(0.5) * coef.c[g]) * (vload(s + a) + vload(s + b));
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type angle_lanes(const FullCoef<Scalar, Space> &coef, int g,
                                                     int a) {
  return vload(&coef.c(g, a));
}
template <class Scalar, class Space>
inline typename HostVector<Scalar>::type bond_lanes(const FullCoef<Scalar, Space> &coef, int g,
                                                    int a, int b) {
  return Scalar(0.5) * (vload(&coef.c(g, a)) + vload(&coef.c(g, b)));
}

// Host variant of SpringKernel: one row (i, j) per work item, the entries in
// the outer loop and the sites of the row in the inner loop, so the inner
// loop runs over contiguous memory with fixed offsets and vectorises. Same
// arithmetic per site as SpringStep::accel, in a different order of sites.
struct RowStepTag {};
struct RowAccelTag {};
template <class Scalar, class Space, class Coef> struct SpringRowKernel {
  SpringStep<Scalar, Space> k;
  Coef coef;
  // ScaledCoef: the owner blocks' packed values (build_owner_blocks), each
  // repeated over a vector's lanes (AVX2 has no multiply-add with a broadcast
  // operand; measured about 8 % faster than broadcasting); empty for the other
  // policies.
  Kokkos::View<const Scalar *, typename Space::memory_space> blocks;
  static constexpr int kBlock = 64;

  // Loop-invariant branches become template arguments so that the inner
  // loops have no control flow (and vectorise).
  void operator()(RowStepTag, int r) const {
    const bool masked = k.present.extent(0) != 0, damped = k.damping.g.extent(0) != 0;
    if (masked)
      damped ? row<true, true, true>(r) : row<true, true, false>(r);
    else
      damped ? row<true, false, true>(r) : row<true, false, false>(r);
  }
  void operator()(RowAccelTag, int r) const {
    k.present.extent(0) != 0 ? row<false, true, false>(r) : row<false, false, false>(r);
  }

  using V = typename HostVector<Scalar>::type;
  static constexpr int kLanes = HostVector<Scalar>::lanes;

  // Rows of at least one vector take the fixed-geometry tiles; the last,
  // partial tile of a row is recomputed over the row's last kLanes sites and
  // only its new sites are updated. Shorter rows take the blocked loop.
  template <bool Step, bool Masked, bool Damped> void row(int r) const {
    const FccLayout &L = k.L;
    const int i = r / L.ny, j = r % L.ny, p = FccLayout::parity(i, j);
    const int M = L.nz / 2, base = L.index(i, j, 1);
    if (M < kLanes || int(k.entries.extent(0)) != gather_table::kEntries) {
      row_blocked<Step, Masked, Damped>(base, M, p);
      return;
    }
    // The scaled medium on a whole lattice: 3x3 blocks per owner, not springs.
    if constexpr (!Masked && std::is_same<Coef, ScaledCoef<Scalar, Space>>::value) {
      if (int(blocks.extent(0)) == gather_table::kBlockNonzeros * kLanes) {
        int off[1 + kStencilCount] = {0};
        for (int q = 0; q < kStencilCount; ++q) {
          const Offset &d = stencil_offsets()[q];
          off[1 + q] = L.offset(d[0], d[1], d[2], p);
        }
        const std::make_index_sequence<gather_table::kBlocks> all_blocks;
        int q0 = 0;
        for (; q0 + kLanes <= M; q0 += kLanes)
          block_tile<Step, Damped>(all_blocks, off, base + q0, 0);
        if (q0 < M)
          block_tile<Step, Damped>(all_blocks, off, base + M - kLanes, q0 - (M - kLanes));
        return;
      }
    }
    const std::make_index_sequence<gather_table::kEntries> all;
    int q0 = 0;
    for (; q0 + kLanes <= M; q0 += kLanes)
      tile<Step, Masked, Damped>(all, base + q0, p, 0);
    if (q0 < M)
      tile<Step, Masked, Damped>(all, base + M - kLanes, p, q0 - (M - kLanes));
  }

  // One vector of sites t0 .. t0 + kLanes - 1, their force in registers over
  // all 120 entries, whose s components are compile-time constants (zeros
  // vanish); only the compact offsets are read from the entry list. Angles'
  // s scale as 1/a, so bonds are weighted by a^2 and the sum by 1/a^2.
  template <bool Step, bool Masked, bool Damped, std::size_t... E>
  void tile(std::index_sequence<E...>, int t0, int p, int first) const {
    const GatherEntry<Scalar> *entries = k.entries.data();
    V f[3] = {};
    (entry<E, Masked>(entries[E].off[p], t0, f), ...);
    const Scalar inv_a2 = Scalar(1) / k.a2;
    Scalar fx[kLanes], fy[kLanes], fz[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      fx[l] = f[0][l] * inv_a2;
      fy[l] = f[1][l] * inv_a2;
      fz[l] = f[2][l] * inv_a2;
    }
    update<Step, Damped>(t0, first, kLanes, fx, fy, fz);
  }

  // s[l] . u(site l) over the lanes, the zero components left out at compile time.
  template <int E, int l> [[gnu::always_inline]] V stretch_term(int o) const {
    constexpr const gather_table::Entry &T = gather_table::kEntry[E];
    V d = {};
    if constexpr (T.s[l][0] != 0)
      d += Scalar(T.s[l][0]) * vload(k.ux.data() + o);
    if constexpr (T.s[l][1] != 0)
      d += Scalar(T.s[l][1]) * vload(k.uy.data() + o);
    if constexpr (T.s[l][2] != 0)
      d += Scalar(T.s[l][2]) * vload(k.uz.data() + o);
    return d;
  }

  template <int E, bool Masked>
  [[gnu::always_inline]] void entry(const int *off, int t0, V *f) const {
    constexpr const gather_table::Entry &T = gather_table::kEntry[E];
    const int a = t0 + off[0], b = t0 + off[1], c = t0 + off[2];
    V delta = stretch_term<E, 0>(a) + stretch_term<E, 1>(b);
    V cd;
    if constexpr (T.sites == 3) {
      delta += stretch_term<E, 2>(c);
      cd = angle_lanes<Scalar>(coef, T.group, a) * delta;
    } else {
      cd = (k.a2 * bond_lanes<Scalar>(coef, T.group, a, b)) * delta;
    }
    if constexpr (Masked) {
      const std::uint8_t *present = k.present.data();
      V m;
      for (int l = 0; l < kLanes; ++l)
        m[l] = Scalar(present[a + l] & present[b + l] & (T.sites == 3 ? present[c + l] : 1));
      cd *= m;
    }
    if constexpr (T.s[T.role][0] != 0)
      f[0] -= cd * Scalar(T.s[T.role][0]);
    if constexpr (T.s[T.role][1] != 0)
      f[1] -= cd * Scalar(T.s[T.role][1]);
    if constexpr (T.s[T.role][2] != 0)
      f[2] -= cd * Scalar(T.s[T.role][2]);
  }

  // Scaled medium, one vector of sites: f = -sum_o scale(o) sum_n B_on u_n,
  // the owners' sums in registers, block by block in the table's order (sorted
  // by owner); which components are nonzero is known at compile time.
  template <bool Step, bool Damped, std::size_t... B>
  void block_tile(std::index_sequence<B...>, const int *off, int t0, int first) const {
    const Scalar *bv = blocks.data();
    V f[3] = {}, acc[3] = {};
    (owner_block<B>(bv, off, t0, f, acc), ...);
    Scalar fx[kLanes], fy[kLanes], fz[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      fx[l] = f[0][l];
      fy[l] = f[1][l];
      fz[l] = f[2][l];
    }
    update<Step, Damped>(t0, first, kLanes, fx, fy, fz);
  }

  // acc_r += B(r, c) u_c for one component (r, c) = (Bit / 3, Bit % 3).
  template <int Mask, int First, std::size_t... Bit>
  [[gnu::always_inline]] static void block_terms(std::index_sequence<Bit...>, const Scalar *bv,
                                                 const V *u, V *acc) {
    ((((Mask >> Bit) & 1)
          ? void(acc[Bit / 3] +=
                 vload(bv + kLanes * (First + __builtin_popcount(Mask & ((1 << Bit) - 1)))) *
                 u[Bit % 3])
          : void()),
     ...);
  }

  template <int B>
  [[gnu::always_inline]] void owner_block(const Scalar *bv, const int *off, int t0, V *f,
                                          V *acc) const {
    constexpr const gather_table::Block &T = gather_table::kBlock[B];
    constexpr int col[3] = {0x49, 0x92, 0x124}; // mask bits of columns x, y, z
    const int o = t0 + off[T.site];
    V u[3] = {};
    if constexpr ((T.mask & col[0]) != 0)
      u[0] = vload(k.ux.data() + o);
    if constexpr ((T.mask & col[1]) != 0)
      u[1] = vload(k.uy.data() + o);
    if constexpr ((T.mask & col[2]) != 0)
      u[2] = vload(k.uz.data() + o);
    block_terms<T.mask, T.first>(std::make_index_sequence<9>{}, bv, u, acc);
    // The owner's last block: scale its sum by the owner's scale.
    if constexpr (B + 1 == gather_table::kBlocks || gather_table::kBlock[B + 1].owner != T.owner) {
      const V sc = vload(coef.scale.data() + t0 + off[T.owner]);
      for (int r = 0; r < 3; ++r) {
        f[r] -= sc * acc[r];
        acc[r] = V{};
      }
    }
  }

  // u(t+dt) (Step) or the acceleration, for sites t0 + q, q in [first, n).
  template <bool Step, bool Damped>
  void update(int t0, int first, int n, const Scalar *fx, const Scalar *fy,
              const Scalar *fz) const {
    const Scalar *ux = k.ux.data(), *uy = k.uy.data(), *uz = k.uz.data();
    const Scalar *damp = k.damping.g.data();
    Scalar *px = k.px.data(), *py = k.py.data(), *pz = k.pz.data();
    for (int q = first; q < n; ++q) {
      const int t = t0 + q;
      const Scalar im = coef.inv_mass(t);
      const Scalar ax = fx[q] * im, ay = fy[q] * im, az = fz[q] * im;
      if (Step) {
        const Scalar gd = Damped ? damp[t] : Scalar(0), inv = Scalar(1) / (Scalar(1) + gd);
        px[t] = (Scalar(2) * ux[t] - (Scalar(1) - gd) * px[t] + k.dt2 * ax) * inv;
        py[t] = (Scalar(2) * uy[t] - (Scalar(1) - gd) * py[t] + k.dt2 * ay) * inv;
        pz[t] = (Scalar(2) * uz[t] - (Scalar(1) - gd) * pz[t] + k.dt2 * az) * inv;
      } else {
        px[t] = ax;
        py[t] = ay;
        pz[t] = az;
      }
    }
  }

  // Entries outer, blocks of sites inner (rows shorter than a vector).
  template <bool Step, bool Masked, bool Damped> void row_blocked(int base, int M, int p) const {
    const Scalar *ux = k.ux.data(), *uy = k.uy.data(), *uz = k.uz.data();
    const std::uint8_t *present = k.present.data();
    const int ne = int(k.entries.extent(0));
    for (int m0 = 0; m0 < M; m0 += kBlock) {
      const int nb = M - m0 < kBlock ? M - m0 : kBlock;
      const int t0 = base + m0;
      Scalar fx[kBlock] = {}, fy[kBlock] = {}, fz[kBlock] = {};
      for (int e = 0; e < ne; ++e) {
        const GatherEntry<Scalar> &E = k.entries(e);
        const int o0 = E.off[p][0], o1 = E.off[p][1], o2 = E.off[p][2];
        const Scalar a0 = E.s[0][0], a1 = E.s[0][1], a2 = E.s[0][2];
        const Scalar b0 = E.s[1][0], b1 = E.s[1][1], b2 = E.s[1][2];
        const Scalar c0 = E.s[2][0], c1 = E.s[2][1], c2 = E.s[2][2];
        const Scalar r0 = E.s[E.role][0], r1 = E.s[E.role][1], r2 = E.s[E.role][2];
        const int g = E.group;
        // Base pointers make every access contiguous in q (vectorisable).
        const Scalar *x0 = ux + t0 + o0, *y0 = uy + t0 + o0, *z0 = uz + t0 + o0;
        const Scalar *x1 = ux + t0 + o1, *y1 = uy + t0 + o1, *z1 = uz + t0 + o1;
        const Scalar *x2 = ux + t0 + o2, *y2 = uy + t0 + o2, *z2 = uz + t0 + o2;
        if (E.sites == 2) {
#pragma omp simd
          for (int q = 0; q < nb; ++q) {
            const int t = t0 + q;
            const Scalar delta =
                a0 * x0[q] + a1 * y0[q] + a2 * z0[q] + b0 * x1[q] + b1 * y1[q] + b2 * z1[q];
            Scalar cd = coef.bond(g, t + o0, t + o1) * delta;
            if (Masked)
              cd *= Scalar(present[t + o0] & present[t + o1]);
            fx[q] -= cd * r0;
            fy[q] -= cd * r1;
            fz[q] -= cd * r2;
          }
        } else {
#pragma omp simd
          for (int q = 0; q < nb; ++q) {
            const int t = t0 + q;
            const Scalar delta = a0 * x0[q] + a1 * y0[q] + a2 * z0[q] + b0 * x1[q] + b1 * y1[q] +
                                 b2 * z1[q] + c0 * x2[q] + c1 * y2[q] + c2 * z2[q];
            Scalar cd = coef.angle(g, t + o0) * delta;
            if (Masked)
              cd *= Scalar(present[t + o0] & present[t + o1] & present[t + o2]);
            fx[q] -= cd * r0;
            fy[q] -= cd * r1;
            fz[q] -= cd * r2;
          }
        }
      }
      update<Step, Damped>(t0, 0, nb, fx, fy, fz);
    }
  }
};

// Uniform medium: 18 fixed 3x3 blocks K_d / m, f/m = -sum_d K_d/m (u_d - u_0).
template <class Scalar, class Space> struct StencilKernel {
  using FV = typename Fields<Scalar, Space>::View;
  using CV = typename Fields<Scalar, Space>::ConstView;
  FccLayout L;
  CV ux, uy, uz;
  FV px, py, pz;
  Damping<Scalar, Space> damping;
  Scalar dt2;
  Scalar K[kStencilCount][9];
  int off[2][kStencilCount];

  KOKKOS_INLINE_FUNCTION void accel(int t, int p, Scalar &ax, Scalar &ay, Scalar &az) const {
    const Scalar x0 = ux(t), y0 = uy(t), z0 = uz(t);
    Scalar fx = 0, fy = 0, fz = 0;
    for (int n = 0; n < kStencilCount; ++n) {
      const int s = t + off[p][n];
      const Scalar dx = ux(s) - x0, dy = uy(s) - y0, dz = uz(s) - z0;
      fx -= K[n][0] * dx + K[n][1] * dy + K[n][2] * dz;
      fy -= K[n][3] * dx + K[n][4] * dy + K[n][5] * dz;
      fz -= K[n][6] * dx + K[n][7] * dy + K[n][8] * dz;
    }
    ax = fx;
    ay = fy;
    az = fz;
  }
  KOKKOS_INLINE_FUNCTION void operator()(StepTag, int i, int j, int m) const {
    const int t = L.index(i, j, m), p = FccLayout::parity(i, j);
    Scalar ax, ay, az;
    accel(t, p, ax, ay, az);
    const Scalar g = damping.at(t), inv = Scalar(1) / (Scalar(1) + g);
    px(t) = (Scalar(2) * ux(t) - (Scalar(1) - g) * px(t) + dt2 * ax) * inv;
    py(t) = (Scalar(2) * uy(t) - (Scalar(1) - g) * py(t) + dt2 * ay) * inv;
    pz(t) = (Scalar(2) * uz(t) - (Scalar(1) - g) * pz(t) + dt2 * az) * inv;
  }
  KOKKOS_INLINE_FUNCTION void operator()(AccelTag, int i, int j, int m) const {
    const int t = L.index(i, j, m), p = FccLayout::parity(i, j);
    Scalar ax, ay, az;
    accel(t, p, ax, ay, az);
    px(t) = ax;
    py(t) = ay;
    pz(t) = az;
  }
};

// Host variant of StencilKernel: one row per work item, the 18 blocks in the
// outer loop and the row's sites in the inner, vectorised loop.
template <class Scalar, class Space> struct StencilRowKernel {
  StencilKernel<Scalar, Space> k;
  static constexpr int kBlock = 128;

  void operator()(RowStepTag, int r) const {
    k.damping.g.extent(0) ? row<true, true>(r) : row<true, false>(r);
  }
  void operator()(RowAccelTag, int r) const { row<false, false>(r); }

  template <bool Step, bool Damped> void row(int r) const {
#ifdef DLM_OLD_STENCIL
    old_row<Step, Damped>(r);
#else
    // Register blocking: each site's force stays in registers over its 18
    // neighbours (no per-neighbour pass over an L1 accumulator), the loop
    // over the row's sites is the vector loop.
    const FccLayout &L = k.L;
    const int i = r / L.ny, j = r % L.ny, p = FccLayout::parity(i, j);
    const int M = L.nz / 2, base = L.index(i, j, 1);
    const Scalar *__restrict ux = k.ux.data() + base, *__restrict uy = k.uy.data() + base,
                             *__restrict uz = k.uz.data() + base;
    const Scalar *__restrict damp = Damped ? k.damping.g.data() + base : nullptr;
    Scalar *__restrict px = k.px.data() + base, *__restrict py = k.py.data() + base,
                       *__restrict pz = k.pz.data() + base;
    int off[kStencilCount];
    for (int n = 0; n < kStencilCount; ++n)
      off[n] = k.off[p][n];
    const Scalar dt2 = k.dt2;
#pragma omp simd
    for (int q = 0; q < M; ++q) {
      const Scalar x = ux[q], y = uy[q], z = uz[q];
      Scalar fx = 0, fy = 0, fz = 0;
#pragma GCC unroll 18
      for (int n = 0; n < kStencilCount; ++n) {
        const int o = off[n] + q;
        const Scalar dx = ux[o] - x, dy = uy[o] - y, dz = uz[o] - z;
        fx -= k.K[n][0] * dx + k.K[n][1] * dy + k.K[n][2] * dz;
        fy -= k.K[n][3] * dx + k.K[n][4] * dy + k.K[n][5] * dz;
        fz -= k.K[n][6] * dx + k.K[n][7] * dy + k.K[n][8] * dz;
      }
      if (Step) {
        const Scalar gd = Damped ? damp[q] : Scalar(0), inv = Scalar(1) / (Scalar(1) + gd);
        px[q] = (Scalar(2) * x - (Scalar(1) - gd) * px[q] + dt2 * fx) * inv;
        py[q] = (Scalar(2) * y - (Scalar(1) - gd) * py[q] + dt2 * fy) * inv;
        pz[q] = (Scalar(2) * z - (Scalar(1) - gd) * pz[q] + dt2 * fz) * inv;
      } else {
        px[q] = fx;
        py[q] = fy;
        pz[q] = fz;
      }
    }
#endif
  }

  template <bool Step, bool Damped> void old_row(int r) const {
    const FccLayout &L = k.L;
    const int i = r / L.ny, j = r % L.ny, p = FccLayout::parity(i, j);
    const int M = L.nz / 2, base = L.index(i, j, 1);
    const Scalar *ux = k.ux.data(), *uy = k.uy.data(), *uz = k.uz.data();
    const Scalar *damp = k.damping.g.data();
    Scalar *px = k.px.data(), *py = k.py.data(), *pz = k.pz.data();
    for (int m0 = 0; m0 < M; m0 += kBlock) {
      const int nb = M - m0 < kBlock ? M - m0 : kBlock;
      const int t0 = base + m0;
      Scalar fx[kBlock] = {}, fy[kBlock] = {}, fz[kBlock] = {};
      const Scalar *x0 = ux + t0, *y0 = uy + t0, *z0 = uz + t0;
      for (int n = 0; n < kStencilCount; ++n) {
        const int o = k.off[p][n];
        const Scalar *xn = x0 + o, *yn = y0 + o, *zn = z0 + o;
        const Scalar K0 = k.K[n][0], K1 = k.K[n][1], K2 = k.K[n][2], K3 = k.K[n][3], K4 = k.K[n][4],
                     K5 = k.K[n][5], K6 = k.K[n][6], K7 = k.K[n][7], K8 = k.K[n][8];
#pragma omp simd
        for (int q = 0; q < nb; ++q) {
          const Scalar dx = xn[q] - x0[q], dy = yn[q] - y0[q], dz = zn[q] - z0[q];
          fx[q] -= K0 * dx + K1 * dy + K2 * dz;
          fy[q] -= K3 * dx + K4 * dy + K5 * dz;
          fz[q] -= K6 * dx + K7 * dy + K8 * dz;
        }
      }
      for (int q = 0; q < nb; ++q) {
        const int t = t0 + q;
        if (Step) {
          const Scalar gd = Damped ? damp[t] : Scalar(0), inv = Scalar(1) / (Scalar(1) + gd);
          px[t] = (Scalar(2) * ux[t] - (Scalar(1) - gd) * px[t] + k.dt2 * fx[q]) * inv;
          py[t] = (Scalar(2) * uy[t] - (Scalar(1) - gd) * py[t] + k.dt2 * fy[q]) * inv;
          pz[t] = (Scalar(2) * uz[t] - (Scalar(1) - gd) * pz[t] + k.dt2 * fz[q]) * inv;
        } else {
          px[t] = fx[q];
          py[t] = fy[q];
          pz[t] = fz[q];
        }
      }
    }
  }
};

// Host: the gather list of every (spring, role) pair, for spacing a.
template <class Scalar>
std::vector<GatherEntry<Scalar>> build_gather_entries(const SpringSet &set, const FccLayout &L) {
  std::vector<GatherEntry<Scalar>> out;
  for (const auto &sp : set.springs()) {
    for (int role = 0; role < sp.sites; ++role) {
      GatherEntry<Scalar> e{};
      e.sites = sp.sites;
      e.role = role;
      e.group = sp.group;
      for (int l = 0; l < sp.sites; ++l) {
        const Offset d = sp.site[l] - sp.site[role];
        for (int p = 0; p < 2; ++p)
          e.off[p][l] = L.offset(d[0], d[1], d[2], p);
        for (int c = 0; c < 3; ++c)
          e.s[l][c] = Scalar(sp.s[l][c]);
      }
      out.push_back(e);
    }
  }
  return out;
}

// Host: the scaled medium's owner blocks B_on (see src/gather_table_gen.cpp)
// for base coefficients c, packed in the order and by the masks of
// gather_table::kBlock. Bonds put half their coefficient on each end. A block
// or component the table leaves out that is not zero (to rounding) means the
// table and SpringSet disagree: std::logic_error.
template <class Scalar>
std::vector<Scalar> build_owner_blocks(const SpringSet &set,
                                       const std::array<double, kCoefficientCount> &c) {
  std::map<std::pair<int, int>, Mat3> B;
  double big = 0;
  for_each_owner_term(set, [&](const Spring &sp, int role, int l, int o, int n, double share) {
    auto it = B.try_emplace({o, n}, Mat3::Zero()).first;
    it->second += share * c[sp.group] * sp.s[role] * sp.s[l].transpose();
    big = std::max(big, it->second.cwiseAbs().maxCoeff());
  });
  std::vector<Scalar> out(gather_table::kBlockNonzeros);
  std::size_t found = 0;
  for (const auto &T : gather_table::kBlock) {
    auto it = B.find({T.owner, T.site});
    if (it == B.end())
      continue; // a block of zeros
    ++found;
    int q = T.first;
    for (int bit = 0; bit < 9; ++bit) {
      const double v = it->second(bit / 3, bit % 3);
      if ((T.mask >> bit) & 1)
        out[q++] = Scalar(v);
      else if (std::abs(v) > 1e-12 * big)
        throw std::logic_error("build_owner_blocks: a nonzero outside the gather table's masks");
    }
  }
  if (found != B.size())
    throw std::logic_error("build_owner_blocks: a block missing from the gather table");
  return out;
}

} // namespace dlm
