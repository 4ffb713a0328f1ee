// The heterogeneity rule, the one place it is written: a spring takes ONE
// coefficient, so that the operator stays symmetric and every spring stays
// translation and rotation invariant. An angle takes the coefficient of its
// pivot (its owner), a bond the mean of the coefficients of its two ends.
// Every kernel's coefficient policy and the scaled medium's owner blocks
// (lattice/owner_terms.hpp) apply it through these two names.
#pragma once

#include "dlm/host_device.hpp"

namespace dlm {

// The part of a bond's coefficient each of its two ends contributes.
inline constexpr double kBondEndShare = 0.5;

// A bond's coefficient from its ends' coefficients (scalars or host vectors
// of Scalar lanes). Scaling by 1/2 is exact, so every association of it with
// a scale factor rounds alike.
template <class Scalar, class T> DLM_HOST_DEVICE T bond_coefficient(const T &a, const T &b) {
  return Scalar(kBondEndShare) * (a + b);
}

} // namespace dlm
