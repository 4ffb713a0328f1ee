// The point sources: each a set of site forces (N per unit of its time
// function), added each step to the update u(t+dt) as the springs' force is,
// over the site's mass and damping.
//
// Declarations only: the members are defined in engine/site_sources.tpp and
// instantiated once per (Scalar, Space) (engine/backends.hpp).
#pragma once

#include "dlm/engine/backends.hpp"
#include "dlm/engine/state.hpp"
#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/scene/source.hpp"

#include <Kokkos_Core.hpp>

#include <vector>

namespace dlm {

template <class Scalar, class Space> class SiteSources {
public:
  using Mem = typename Space::memory_space;

  // Adds a source over L's sites: dt^2 / m / (1 + g) per unit force, with m
  // the sites' masses and g their sponge damping (empty: none). Returns its id.
  int add(const std::vector<SiteForce> &forces, const FccLayout &L, double dt,
          const Kokkos::View<double *, Kokkos::HostSpace> &mass,
          const std::vector<double> &damping);
  std::size_t size() const { return sources_.size(); }

  // Adds `amplitudes[s]` (source s's time function at t_n) times source s
  // into the update's level (s.px, s.py, s.pz).
  void inject(const std::vector<double> &amplitudes, const State<Scalar, Space> &s) const;

  // nvcc rejects an extended __host__ __device__ lambda (KOKKOS_LAMBDA) inside
  // a private member function or one whose signature names a private type,
  // so these are public; they are inject's implementation.
  struct SourceDev {
    Kokkos::View<int *, Mem> site;
    Kokkos::View<Scalar *[3], Mem> w;
  };
  void inject(const SourceDev &src, Scalar amp, const State<Scalar, Space> &s) const;

private:
  std::vector<SourceDev> sources_;
};

#define DLM_EXTERN_SITE_SOURCES(T, S) extern template class SiteSources<T, S>;
DLM_FOR_EACH_BACKEND(DLM_EXTERN_SITE_SOURCES)
#undef DLM_EXTERN_SITE_SOURCES

} // namespace dlm
