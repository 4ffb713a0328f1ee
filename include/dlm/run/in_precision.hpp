// Output values in the run's precision.
#pragma once

#include <vector>

namespace dlm {

// A float run stores float32 (rounded once, here), a double run float64.
template <class Scalar> auto in_precision(const std::vector<double> &v) {
  if constexpr (sizeof(Scalar) == 8)
    return v;
  else
    return std::vector<float>(v.begin(), v.end());
}

} // namespace dlm
