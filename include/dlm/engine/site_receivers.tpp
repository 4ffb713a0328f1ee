// Definitions of engine/site_receivers.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS), through
// engine/engine.tpp.
#pragma once

#include "dlm/engine/lattice_site.hpp"
#include "dlm/engine/site_receivers.hpp"
#include "dlm/parallel/ranks.hpp"

#include <Kokkos_Core.hpp>

namespace dlm {

template <class Scalar, class Space>
void SiteReceivers<Scalar, Space>::set(const std::vector<std::vector<SiteWeight>> &weights,
                                       int samples, const FccLayout &L, bool decomposed) {
  std::vector<int> ptr{0}, site;
  std::vector<double> w;
  int reads_halo = 0;
  for (const auto &r : weights) {
    for (const auto &sw : r) {
      require_site(L, sw.site, "set_receivers", decomposed);
      reads_halo = reads_halo || sw.site[0] < 0 || sw.site[0] >= L.nx || sw.site[1] < 0 ||
                   sw.site[1] >= L.ny;
      site.push_back(L.index(sw.site[0], sw.site[1], FccLayout::m_of(sw.site[2])));
      w.push_back(sw.w);
    }
    ptr.push_back(int(site.size()));
  }
  rec_ptr_ = Kokkos::View<int *, Mem>("rec_ptr", ptr.size());
  rec_site_ = Kokkos::View<int *, Mem>("rec_site", site.size());
  rec_w_ = Kokkos::View<Scalar *, Mem>("rec_w", w.size());
  auto hp = Kokkos::create_mirror_view(rec_ptr_);
  auto hs = Kokkos::create_mirror_view(rec_site_);
  auto hw = Kokkos::create_mirror_view(rec_w_);
  for (std::size_t i = 0; i < ptr.size(); ++i)
    hp(i) = ptr[i];
  for (std::size_t i = 0; i < site.size(); ++i) {
    hs(i) = site[i];
    hw(i) = Scalar(w[i]);
  }
  Kokkos::deep_copy(rec_ptr_, hp);
  Kokkos::deep_copy(rec_site_, hs);
  Kokkos::deep_copy(rec_w_, hw);
  record_ =
      Kokkos::View<Scalar **, Kokkos::LayoutRight, Mem>("receivers", 3 * weights.size(), samples);
  nrec_ = int(weights.size());
  // Collective: every rank exchanges before recording if any rank must.
  reads_halo_ = decomposed && max_over_ranks(reads_halo) != 0;
}

template <class Scalar, class Space>
void SiteReceivers<Scalar, Space>::record(int sample, const State<Scalar, Space> &s) const {
  if (nrec_ == 0 || sample >= int(record_.extent(1)))
    return;
  auto ptr = rec_ptr_;
  auto site = rec_site_;
  auto w = rec_w_;
  auto rec = record_;
  auto ux = s.ux, uy = s.uy, uz = s.uz;
  Kokkos::parallel_for(
      "dlm::record", Kokkos::RangePolicy<Space>(0, nrec_), KOKKOS_LAMBDA(int r) {
        Scalar vx = 0, vy = 0, vz = 0;
        for (int e = ptr(r); e < ptr(r + 1); ++e) {
          vx += w(e) * ux(site(e));
          vy += w(e) * uy(site(e));
          vz += w(e) * uz(site(e));
        }
        rec(3 * r, sample) = vx;
        rec(3 * r + 1, sample) = vy;
        rec(3 * r + 2, sample) = vz;
      });
}

} // namespace dlm
