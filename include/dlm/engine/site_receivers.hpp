// The receivers: each a weighted sum of sites' displacements, sampled into
// one column per sample of a device record [3 * receiver + component][sample].
//
// Declarations only: the members are defined in engine/site_receivers.tpp and
// instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/state.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/scene/source.hpp"

#include <Kokkos_Core.hpp>

#include <stdexcept>
#include <vector>

namespace dlm {

template <class Scalar, class Space> class SiteReceivers {
public:
  using Mem = typename Space::memory_space;

  // The receivers' site weights over L, and room for `samples` samples. In a
  // decomposed run (`decomposed`) their sites may lie in the two-row halo;
  // collective there.
  void set(const std::vector<std::vector<SiteWeight>> &weights, int samples, const FccLayout &L,
           bool decomposed);
  // Some rank's receivers read the halo: every rank fills it before record.
  bool reads_halo() const { return reads_halo_; }
  // Samples u(t) of s at every receiver into column `sample` (halo filled
  // where reads_halo()); past the last column, nothing.
  void record(int sample, const State<Scalar, Space> &s) const;
  // Host copy [3 * receiver + component][sample].
  auto recorded() const {
    return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), record_);
  }
  // Uploads receiver samples (a host view shaped like recorded()), e.g. those
  // of a checkpoint.
  template <class HostView> void set_recorded(const HostView &h) {
    if (h.extent(0) != record_.extent(0) || h.extent(1) != record_.extent(1))
      throw std::invalid_argument("Engine::set_recorded: shape differs from set_receivers");
    Kokkos::deep_copy(record_, h);
  }

private:
  int nrec_ = 0;
  Kokkos::View<int *, Mem> rec_ptr_, rec_site_;
  Kokkos::View<Scalar *, Mem> rec_w_;
  Kokkos::View<Scalar **, Kokkos::LayoutRight, Mem> record_;
  bool reads_halo_ = false;
};

#define DLM_EXTERN_SITE_RECEIVERS(T, S) extern template class SiteReceivers<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_SITE_RECEIVERS)
#undef DLM_EXTERN_SITE_RECEIVERS

} // namespace dlm
