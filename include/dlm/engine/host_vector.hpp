// Host vectors for the row kernels: GCC/Clang vector extensions of 32 bytes
// (one AVX2 register), and a spring's coefficient over the lanes of a vector
// of receiving sites, per coefficient policy.
#pragma once

#include "dlm/engine/coefficients.hpp"

namespace dlm {

// Unaligned loads go through memcpy.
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
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type angle_lanes(const UniformCoef<Scalar, Mem> &coef, int g,
                                                     int) {
  return typename HostVector<Scalar>::type{} + coef.c[g];
}
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type bond_lanes(const UniformCoef<Scalar, Mem> &coef, int g,
                                                    int, int) {
  return typename HostVector<Scalar>::type{} + coef.c[g];
}
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type angle_lanes(const ScaledCoef<Scalar, Mem> &coef, int g,
                                                     int a) {
  return coef.c[g] * vload(coef.scale.data() + a);
}
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type bond_lanes(const ScaledCoef<Scalar, Mem> &coef, int g,
                                                    int a, int b) {
  const Scalar *s = coef.scale.data();
  return coef.c[g] * bond_coefficient<Scalar>(vload(s + a), vload(s + b));
}
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type angle_lanes(const FullCoef<Scalar, Mem> &coef, int g,
                                                     int a) {
  return vload(&coef.c(g, a));
}
template <class Scalar, class Mem>
inline typename HostVector<Scalar>::type bond_lanes(const FullCoef<Scalar, Mem> &coef, int g, int a,
                                                    int b) {
  return bond_coefficient<Scalar>(vload(&coef.c(g, a)), vload(&coef.c(g, b)));
}

} // namespace dlm
