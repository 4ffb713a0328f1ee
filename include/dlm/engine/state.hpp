// Displacement state on the FCC sites (lattice/fcc_layout.hpp), as
// structure-of-arrays Kokkos Views: two time levels of three components.
#pragma once

#include "dlm/lattice/fcc_layout.hpp"

#include <Kokkos_Core.hpp>

#include <utility>

namespace dlm {

template <class Scalar, class Space> struct State {
  using memory_space = typename Space::memory_space;
  using Field = Kokkos::View<Scalar *, Kokkos::LayoutRight, memory_space>;

  FccLayout layout;
  Field ux, uy, uz; // u(t)
  Field px, py, pz; // u(t - dt), overwritten in place by u(t + dt)

  explicit State(const FccLayout &L)
      : layout(L), ux("ux", L.padded_size()), uy("uy", L.padded_size()), uz("uz", L.padded_size()),
        px("ux_prev", L.padded_size()), py("uy_prev", L.padded_size()),
        pz("uz_prev", L.padded_size()) {}

  // After a step the "previous" arrays hold u(t + dt): swap the roles.
  void swap_levels() {
    std::swap(ux, px);
    std::swap(uy, py);
    std::swap(uz, pz);
  }
};

} // namespace dlm
