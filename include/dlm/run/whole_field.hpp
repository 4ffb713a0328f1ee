// The whole grid's copy of one of the engine's fields, at rank 0.
#pragma once

#include "dlm/io/gather.hpp"
#include "dlm/run/rank_box.hpp"

#include <Kokkos_Core.hpp>

namespace dlm {

template <class Scalar, class Space>
using HostField = typename Kokkos::View<Scalar *, Kokkos::LayoutRight, Space>::HostMirror;

// A field of this rank's box (layout box.L) on the host, padded like box.Lg
// and whole at rank 0 (empty on the other ranks); on one rank the field
// itself. Collective.
template <class Scalar, class Space, class Field>
HostField<Scalar, Space> whole_field(const Field &f, const RankBox &box) {
  HostField<Scalar, Space> h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
  if (!box.sub)
    return h;
  HostField<Scalar, Space> w("whole", box.root ? box.Lg.padded_size() : 0);
  gather_box_rows(box_rows(h.data(), box.L, sizeof(Scalar)), box.sub->decomposition, box.Lg,
                  sizeof(Scalar), w.data());
  return w;
}

} // namespace dlm
