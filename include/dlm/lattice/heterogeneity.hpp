// The heterogeneity rule, the one place it is written: a spring takes ONE
// coefficient, so that the operator stays symmetric and every spring stays
// translation and rotation invariant. An angle takes the coefficient of its
// pivot (its owner), a bond the mean of the coefficients of its two ends.
// Every kernel's coefficient policy and the scaled medium's owner blocks
// (lattice/owner_terms.hpp) apply it through these two names.
#pragma once

#include "dlm/core/host_device.hpp"

#include <type_traits>

namespace dlm {

// The part of a bond's coefficient each of its two ends contributes.
inline constexpr double kBondEndShare = 0.5;

// A bond's coefficient from its ends' coefficients (scalars or host vectors
// of Scalar lanes). Scaling by 1/2 is exact, so every association of it with
// a scale factor rounds alike. The host vectors (engine/host_vector.hpp) get
// a host-only twin of the same expression: nvcc compiles a __host__ __device__
// template for the device too, and GCC vector types have no device code.
template <class Scalar, class T>
DLM_HOST_DEVICE std::enable_if_t<std::is_arithmetic_v<T>, T> bond_coefficient(const T &a,
                                                                              const T &b) {
  return Scalar(kBondEndShare) * (a + b);
}
template <class Scalar, class T>
inline std::enable_if_t<!std::is_arithmetic_v<T>, T> bond_coefficient(const T &a, const T &b) {
  return Scalar(kBondEndShare) * (a + b);
}

} // namespace dlm
