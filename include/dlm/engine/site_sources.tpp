// Definitions of engine/site_sources.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS), through
// engine/engine.tpp.
#pragma once

#include "dlm/engine/lattice_site.hpp"
#include "dlm/engine/site_sources.hpp"

#include <Kokkos_Core.hpp>

#include <array>
#include <map>

namespace dlm {

template <class Scalar, class Space>
int SiteSources<Scalar, Space>::add(const std::vector<SiteForce> &forces, const FccLayout &L,
                                    double dt,
                                    const Kokkos::View<double *, Kokkos::HostSpace> &mass,
                                    const std::vector<double> &damping) {
  // One entry per site: inject adds in parallel, so a repeated site would race.
  std::map<int, std::array<double, 3>> merged;
  for (const auto &f : forces) {
    require_site(L, f.site, "add_source");
    auto &acc = merged[L.index(f.site[0], f.site[1], FccLayout::m_of(f.site[2]))];
    for (int c = 0; c < 3; ++c)
      acc[c] += f.f[c];
  }
  SourceDev s;
  s.site = Kokkos::View<int *, Mem>("src_site", merged.size());
  s.w = Kokkos::View<Scalar *[3], Mem>("src_w", merged.size());
  auto hs = Kokkos::create_mirror_view(s.site);
  auto hw = Kokkos::create_mirror_view(s.w);
  std::size_t e = 0;
  for (const auto &[idx, f] : merged) {
    hs(e) = idx;
    // dt^2 / m / (1 + g): the force enters the same update as the springs'.
    const double g = damping.empty() ? 0.0 : damping[idx];
    for (int c = 0; c < 3; ++c)
      hw(e, c) = Scalar(f[c] * dt * dt / mass(idx) / (1.0 + g));
    ++e;
  }
  Kokkos::deep_copy(s.site, hs);
  Kokkos::deep_copy(s.w, hw);
  sources_.push_back(s);
  return int(sources_.size()) - 1;
}

template <class Scalar, class Space>
void SiteSources<Scalar, Space>::inject(const std::vector<double> &amplitudes,
                                        const State<Scalar, Space> &s) const {
  for (std::size_t q = 0; q < sources_.size() && q < amplitudes.size(); ++q)
    inject(sources_[q], Scalar(amplitudes[q]), s);
}

template <class Scalar, class Space>
void SiteSources<Scalar, Space>::inject(const SourceDev &src, Scalar amp,
                                        const State<Scalar, Space> &s) const {
  auto site = src.site;
  auto w = src.w;
  auto px = s.px, py = s.py, pz = s.pz;
  Kokkos::parallel_for(
      "dlm::source", Kokkos::RangePolicy<Space>(0, int(site.extent(0))), KOKKOS_LAMBDA(int e) {
        px(site(e)) += amp * w(e, 0);
        py(site(e)) += amp * w(e, 1);
        pz(site(e)) += amp * w(e, 2);
      });
}

} // namespace dlm
