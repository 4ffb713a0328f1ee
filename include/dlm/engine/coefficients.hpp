// Coefficient policies: where a spring's coefficient and a site's 1/m come
// from, one per medium representation (lattice/site_medium.hpp). Each applies
// the heterogeneity rule of lattice/heterogeneity.hpp.
#pragma once

#include "dlm/engine/verlet.hpp"
#include "dlm/lattice/heterogeneity.hpp"
#include "dlm/lattice/springs.hpp"

#include <Kokkos_Core.hpp>

#include <cstdint>

namespace dlm {

template <class Scalar, class Mem> struct UniformCoef {
  Scalar c[kCoefficientCount];
  Scalar inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int) const { return c[g]; }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int, int) const { return c[g]; }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int) const { return inv_mass_; }
};

// The paper's C(x) = s(x) C_base: one scalar per particle (and its mass).
template <class Scalar, class Mem> struct ScaledCoef {
  Scalar c[kCoefficientCount];
  typename Fields<Scalar, Mem>::ConstView scale, inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return c[g] * scale(p); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return c[g] * bond_coefficient<Scalar>(scale(p), scale(q));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return inv_mass_(s); }
};

// A small integer per particle into a table of coefficient sets.
template <class Scalar, class Mem> struct IndexedCoef {
  Kokkos::View<const Scalar **, Kokkos::LayoutRight, Mem> table; // [n][21]
  typename Fields<Scalar, Mem>::ConstView table_inv_mass;        // [n]
  Kokkos::View<const std::uint8_t *, Mem> index;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return table(index(p), g); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return bond_coefficient<Scalar>(table(index(p), g), table(index(q), g));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return table_inv_mass(index(s)); }
};

// 21 coefficients per particle, [21][sites] so that a group is contiguous.
template <class Scalar, class Mem> struct FullCoef {
  Kokkos::View<const Scalar **, Kokkos::LayoutRight, Mem> c; // [21][n]
  typename Fields<Scalar, Mem>::ConstView inv_mass_;
  KOKKOS_INLINE_FUNCTION Scalar angle(int g, int p) const { return c(g, p); }
  KOKKOS_INLINE_FUNCTION Scalar bond(int g, int p, int q) const {
    return bond_coefficient<Scalar>(c(g, p), c(g, q));
  }
  KOKKOS_INLINE_FUNCTION Scalar inv_mass(int s) const { return inv_mass_(s); }
};

} // namespace dlm
