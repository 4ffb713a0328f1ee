// A host vector as a new View of the device (each element converted): the
// tables the engine and its layers build on the host, copied once.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace dlm::detail {

template <class V, class T> V to_device(const std::string &name, const std::vector<T> &h) {
  V d(name, h.size());
  auto m = Kokkos::create_mirror_view(d);
  for (std::size_t i = 0; i < h.size(); ++i)
    m(i) = typename V::value_type(h[i]);
  Kokkos::deep_copy(d, m);
  return d;
}

} // namespace dlm::detail
