// Definitions of engine/engine.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS).
#pragma once

#include "dlm/engine/absorbing_layers.tpp"
#include "dlm/engine/device_copy.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/engine/grid_halo.tpp"
#include "dlm/engine/host_vector.hpp"
#include "dlm/engine/owner_blocks.hpp"
#include "dlm/engine/site_receivers.tpp"
#include "dlm/engine/site_sources.tpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/parallel/ranks.hpp"

#include <KokkosBlas1_dot.hpp>
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace dlm {

template <class Scalar, class Space>
Engine<Scalar, Space>::Engine(const SiteMedium &med, const EngineOptions &opt)
    : L_(med.layout), state_(med.layout), opt_(opt), rep_(med.rep), ax_("ax", 0), ay_("ay", 0),
      az_("az", 0), halo_(med.layout, opt.grid) {
  if (opt.dt <= 0)
    throw std::invalid_argument("Engine: dt must be positive");
  dt2_ = Scalar(opt.dt * opt.dt);
  opt_.kernel = resolve_kernel_family<Space>(opt.kernel);
  use_stencil_ = med.rep == Representation::Uniform && !opt.force_spring_kernel;
  build_medium(med);
  layers_ =
      AbsorbingLayers<Scalar, Space>(med, opt_.absorber, opt_.grid, opt_.dt, opt_.kernel, halo_);
  opt_.absorber.pml.window_medium.reset(); // built for the layers only
  if (layers_.damping_field().extent(0) > 0) {
    stencil_.damping.g = layers_.damping_field();
    springs_.damping.g = layers_.damping_field();
  }
  build_surface();
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::step(const std::vector<double> &amplitudes) {
  const Field u[3] = {state_.ux, state_.uy, state_.uz};
  const Field next[3] = {state_.px, state_.py, state_.pz};
  halo_.around(u, [&](const RowWindow &w) { run_kernel(Pass::Step, w); });
  layers_.apply(halo_, u, next);
  sources_.inject(amplitudes, state_);
  state_.swap_levels();
  ++step_;
}

template <class Scalar, class Space> void Engine<Scalar, Space>::record(int sample) {
  if (receivers_.reads_halo())
    fill_halos();
  receivers_.record(sample, state_);
}

template <class Scalar, class Space>
typename Engine<Scalar, Space>::Energy Engine<Scalar, Space>::energy() {
  ensure_scratch();
  fill_halos();
  run_kernel(Pass::Accel);
  Energy e;
  const double dt2 = opt_.dt * opt_.dt;
  if (one_mass()) {
    // One mass: BLAS-1 dots over the padded arrays (halo accelerations are 0).
    const double m = uniform_mass_;
    const double pot =
        -0.5 * m *
        (double(KokkosBlas::dot(state_.px, ax_)) + double(KokkosBlas::dot(state_.py, ay_)) +
         double(KokkosBlas::dot(state_.pz, az_)));
    e.potential = pot;
    e.kinetic = 0.5 * m / dt2 * kinetic_sum(false);
  } else {
    e.kinetic = 0.5 / dt2 * kinetic_sum(true);
    e.potential = potential_sum();
  }
  if (opt_.grid.subdomain) {
    // The boxes' sums added in rank order: the same total on every rank.
    const auto all = gather_all({e.kinetic, e.potential});
    e = Energy{};
    for (std::size_t r = 0; r < all.size(); r += 2) {
      e.kinetic += all[r];
      e.potential += all[r + 1];
    }
  }
  return e;
}

template <class Scalar, class Space>
typename Engine<Scalar, Space>::Extreme Engine<Scalar, Space>::max_displacement() const {
  auto ux = state_.ux, uy = state_.uy, uz = state_.uz;
  using Red = Kokkos::MaxLoc<double, int, Space>;
  typename Red::value_type v;
  const FccLayout L = L_;
  Kokkos::parallel_reduce(
      "dlm::max_u", Kokkos::RangePolicy<Space>(0, int(L.padded_size())),
      KOKKOS_LAMBDA(int s, typename Red::value_type &acc) {
        const double a = double(ux(s)) * ux(s) + double(uy(s)) * uy(s) + double(uz(s)) * uz(s);
        const double val = (a == a && a <= 1e300) ? a : 1e308; // NaN/Inf -> huge
        if (val > acc.val) {
          acc.val = val;
          acc.loc = s;
        }
      },
      Red(v));
  int i, j, m;
  L.site_of(std::size_t(v.loc), i, j, m);
  std::array<int, 3> site{i, j, FccLayout::k_of(i, j, m)};
  double val = v.val;
  if (opt_.grid.subdomain) {
    // The largest over the boxes (the first rank's on a tie), in grid indices.
    const auto &o = opt_.grid.subdomain->box.origin;
    const auto all =
        gather_all({val, double(site[0] + o[0]), double(site[1] + o[1]), double(site[2] + o[2])});
    for (std::size_t r = 0; r < all.size(); r += 4)
      if (r == 0 || all[r] > val) {
        val = all[r];
        site = {int(all[r + 1]), int(all[r + 2]), int(all[r + 3])};
      }
  }
  Extreme ex;
  ex.finite = val < 1e308;
  ex.value = ex.finite ? std::sqrt(val) : INFINITY;
  ex.site = site;
  return ex;
}

template <class Scalar, class Space> double Engine<Scalar, Space>::spring_energy() {
  fill_halos();
  SpringStep<Scalar, Mem> k = springs_;
  k.ux = state_.ux;
  k.uy = state_.uy;
  k.uz = state_.uz;
  double e = 0;
  with_coef([&](const auto &coef) {
    using Coef = std::decay_t<decltype(coef)>;
    e = SpringLaunch<Scalar, Space, Coef>::energy(k, coef);
  });
  return e;
}

template <class Scalar, class Space>
std::array<std::vector<double>, 3> Engine<Scalar, Space>::accelerations() {
  ensure_scratch();
  fill_halos();
  run_kernel(Pass::Accel);
  std::array<std::vector<double>, 3> out;
  const Field comps[3] = {ax_, ay_, az_};
  for (int c = 0; c < 3; ++c) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), comps[c]);
    out[c].assign(h.data(), h.data() + h.extent(0));
  }
  return out;
}

// The pass's output: u(t+dt) over u(t-dt), or the acceleration scratch.
template <class Scalar, class Space>
void Engine<Scalar, Space>::run_kernel(Pass pass, const RowWindow &w) {
  const bool accel = pass == Pass::Accel;
  const Field ox = accel ? ax_ : state_.px, oy = accel ? ay_ : state_.py,
              oz = accel ? az_ : state_.pz;
  auto bind = [&](auto &k) {
    k.ux = state_.ux;
    k.uy = state_.uy;
    k.uz = state_.uz;
    k.px = ox;
    k.py = oy;
    k.pz = oz;
  };
  SpringStep<Scalar, Mem> k = springs_;
  bind(k);
  if (use_stencil_) {
    StencilKernel<Scalar, Mem> st = stencil_;
    bind(st);
    StencilLaunch<Scalar, Space>::run(pass, opt_.kernel, st, w);
    if (st.m_first > 1) // the sites a free surface cuts springs of
      SpringLaunch<Scalar, Space, UniformCoef<Scalar, Mem>>::surface(pass, k, uniform_, st.m_first,
                                                                     w);
    return;
  }
  with_coef([&](const auto &coef) {
    using Coef = std::decay_t<decltype(coef)>;
    SpringLaunch<Scalar, Space, Coef>::run(pass, opt_.kernel, k, coef, scaled_blocks_, w);
  });
}

template <class Scalar, class Space>
template <class F>
void Engine<Scalar, Space>::with_coef(F &&f) const {
  switch (rep_) {
  case Representation::Uniform:
    return f(uniform_);
  case Representation::Scaled:
    return f(scaled_);
  case Representation::Indexed:
    return f(indexed_);
  case Representation::Full:
    return f(full_);
  }
}

template <class Scalar, class Space> void Engine<Scalar, Space>::ensure_scratch() {
  if (ax_.extent(0) != L_.padded_size()) {
    ax_ = Field("ax", L_.padded_size());
    ay_ = Field("ay", L_.padded_size());
    az_ = Field("az", L_.padded_size());
  }
}

template <class Scalar, class Space>
double Engine<Scalar, Space>::kinetic_sum(bool weighted) const {
  auto ux = state_.ux, uy = state_.uy, uz = state_.uz;
  auto px = state_.px, py = state_.py, pz = state_.pz;
  auto mass = mass_dev_;
  double sum = 0;
  const FccLayout L = L_;
  Kokkos::parallel_reduce(
      "dlm::kinetic_sum", site_policy<Space>(L),
      KOKKOS_LAMBDA(int i, int j, int m, double &acc) {
        const int s = L.index(i, j, m);
        const double dx = double(ux(s)) - px(s), dy = double(uy(s)) - py(s),
                     dz = double(uz(s)) - pz(s);
        acc += (weighted ? mass(s) : 1.0) * (dx * dx + dy * dy + dz * dz);
      },
      sum);
  return sum;
}

template <class Scalar, class Space> double Engine<Scalar, Space>::potential_sum() const {
  auto px = state_.px, py = state_.py, pz = state_.pz;
  auto ax = ax_, ay = ay_, az = az_;
  auto mass = mass_dev_;
  const FccLayout L = L_;
  double sum = 0;
  Kokkos::parallel_reduce(
      "dlm::potential_sum", site_policy<Space>(L),
      KOKKOS_LAMBDA(int i, int j, int m, double &acc) {
        const int s = L.index(i, j, m);
        acc -=
            0.5 * mass(s) * (double(px(s)) * ax(s) + double(py(s)) * ay(s) + double(pz(s)) * az(s));
      },
      sum);
  return sum;
}

template <class Scalar, class Space> void Engine<Scalar, Space>::fill_halos() {
  const Field u[3] = {state_.ux, state_.uy, state_.uz};
  halo_.fill(u);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::build_medium(const SiteMedium &in) {
  const std::size_t n = L_.padded_size();
  // Halo slots take the medium of their periodic image or nearest site.
  // A decomposed run's slice has them already (the whole grid's values).
  SiteMedium med = in;
  if (!opt_.grid.subdomain)
    for (int i = -2; i < L_.nx + 2; ++i)
      for (int j = -2; j < L_.ny + 2; ++j)
        for (int m = 0; m < L_.nzh; ++m) {
          const std::size_t dst = L_.index(i, j, m),
                            src = halo_source(L_, opt_.grid.periodic, i, j, m);
          if (src == dst)
            continue;
          if (!med.scale.empty())
            med.scale[dst] = med.scale[src];
          if (!med.mass.empty())
            med.mass[dst] = med.mass[src];
          if (!med.index.empty())
            med.index[dst] = med.index[src];
          if (!med.full.empty())
            med.full[dst] = med.full[src];
        }
  mass_host_ = Kokkos::View<double *, Kokkos::HostSpace>("mass_host", n);
  std::vector<double> mass(n), inv_mass(n);
  for (std::size_t s = 0; s < n; ++s) {
    inv_mass[s] = 1.0 / med.mass_at(s); // the medium's; the kernels scale the surface's
    const std::uint8_t code = opt_.grid.free_surface ? surface_code(L_, s) : kBelow;
    mass[s] = med.mass_at(s) / surface_inv_mass_scale<double>(&code, 0);
    mass_host_(s) = mass[s];
  }
  if (!one_mass()) // one mass: the energy takes BLAS dots
    mass_dev_ = detail::to_device<Kokkos::View<double *, Mem>>("mass", mass);
  const SpringSet set(med.spacing);
  if (use_stencil_) {
    const Stencil st = build_stencil(set, med.table[0]);
    const double m = med.table_mass[0];
    stencil_.L = L_;
    stencil_.dt2 = dt2_;
    if (opt_.grid.free_surface) {
      // A free surface cuts only the springs of sites within the set's reach
      // in k of the top (k < reach: row slots m < 1 + ceil(reach / 2)); the
      // stencil, which holds every spring, is exact below them.
      int reach = 0;
      for (const Spring &sp : set.springs())
        for (int l = 0; l < sp.sites; ++l)
          for (int r = 0; r < sp.sites; ++r)
            reach = std::max(reach, std::abs(sp.site[l][2] - sp.site[r][2]));
      stencil_.m_first = std::min(1 + (reach + 1) / 2, L_.nz / 2 + 1);
    }
    const auto offs = stencil_compact_offsets(L_);
    for (int q = 0; q < kStencilCount; ++q) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          stencil_.K[q][3 * r + c] = Scalar(st.neighbour[q](r, c) / m);
      stencil_.off[0][q] = offs.off[0][q];
      stencil_.off[1][q] = offs.off[1][q];
    }
  }
  uniform_mass_ = med.rep == Representation::Uniform ? med.table_mass[0] : 0.0;
  const auto entries = build_gather_entries<Scalar>(set, L_);
  Kokkos::View<GatherEntry<Scalar> *, Mem> dev("gather", entries.size());
  auto h = Kokkos::create_mirror_view(dev);
  for (std::size_t e = 0; e < entries.size(); ++e)
    h(e) = entries[e];
  Kokkos::deep_copy(dev, h);
  springs_.L = L_;
  springs_.entries = dev;
  springs_.dt2 = dt2_;
  springs_.a2 = Scalar(med.spacing * med.spacing);
  upload_coefficients(med, set, inv_mass);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::upload_coefficients(const SiteMedium &med, const SpringSet &set,
                                                const std::vector<double> &inv_mass) {
  const std::size_t n = L_.padded_size();
  switch (med.rep) {
  case Representation::Uniform:
    for (int g = 0; g < kCoefficientCount; ++g)
      uniform_.c[g] = Scalar(med.table[0][g]);
    uniform_.inv_mass_ = Scalar(1.0 / med.table_mass[0]);
    break;
  case Representation::Scaled:
    for (int g = 0; g < kCoefficientCount; ++g)
      scaled_.c[g] = Scalar(med.table[0][g]);
    scaled_.scale = detail::to_device<Field>("scale", med.scale);
    scaled_.inv_mass_ = detail::to_device<Field>("inv_mass", inv_mass);
    if constexpr (kHostSpace<Space>) {
      // The row kernel's owner blocks, each value over a vector's lanes.
      const auto b = build_owner_blocks<Scalar>(set, med.table[0]);
      constexpr int lanes = HostVector<Scalar>::lanes;
      Kokkos::View<Scalar *, Mem> v("owner_blocks", b.size() * lanes);
      for (std::size_t q = 0; q < v.extent(0); ++q)
        v(q) = b[q / lanes];
      scaled_blocks_ = v;
    }
    break;
  case Representation::Indexed: {
    Kokkos::View<Scalar **, Kokkos::LayoutRight, Mem> table("table", med.table.size(),
                                                            kCoefficientCount);
    auto ht = Kokkos::create_mirror_view(table);
    std::vector<double> tim(med.table.size());
    for (std::size_t t = 0; t < med.table.size(); ++t) {
      for (int g = 0; g < kCoefficientCount; ++g)
        ht(t, g) = Scalar(med.table[t][g]);
      tim[t] = 1.0 / med.table_mass[t];
    }
    Kokkos::deep_copy(table, ht);
    indexed_.table = table;
    indexed_.table_inv_mass = detail::to_device<Field>("table_inv_mass", tim);
    Kokkos::View<std::uint8_t *, Mem> idx("index", n);
    auto hi = Kokkos::create_mirror_view(idx);
    for (std::size_t s = 0; s < n; ++s)
      hi(s) = med.index[s];
    Kokkos::deep_copy(idx, hi);
    indexed_.index = idx;
    break;
  }
  case Representation::Full: {
    Kokkos::View<Scalar **, Kokkos::LayoutRight, Mem> c("coefficients", kCoefficientCount, n);
    auto hc = Kokkos::create_mirror_view(c);
    for (std::size_t s = 0; s < n; ++s)
      for (int g = 0; g < kCoefficientCount; ++g)
        hc(g, s) = Scalar(med.full[s][g]);
    Kokkos::deep_copy(c, hc);
    full_.c = c;
    full_.inv_mass_ = detail::to_device<Field>("inv_mass", inv_mass);
    break;
  }
  }
}

// A free surface cuts the springs of the sites at the top: which are present.
template <class Scalar, class Space> void Engine<Scalar, Space>::build_surface() {
  const std::size_t n = L_.padded_size();
  if (opt_.grid.free_surface) {
    Kokkos::View<std::uint8_t *, Mem> present("present", n);
    auto h = Kokkos::create_mirror_view(present);
    for (std::size_t s = 0; s < n; ++s)
      h(s) = surface_code(L_, s);
    Kokkos::deep_copy(present, h);
    springs_.present = present;
  }
}

} // namespace dlm
