// Definitions of engine/engine.hpp; included only by the generated
// instantiation units (CMakeLists.txt, DLM_INSTANTIATIONS).
#pragma once

#include "dlm/engine/device_copy.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/engine/host_vector.hpp"
#include "dlm/engine/owner_blocks.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/parallel/ranks.hpp"

#include <KokkosBlas1_dot.hpp>
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>

namespace dlm {

template <class Scalar, class Space>
Engine<Scalar, Space>::Engine(const SiteMedium &med, const EngineOptions &opt)
    : L_(med.layout), state_(med.layout), opt_(opt), rep_(med.rep), ax_("ax", 0), ay_("ay", 0),
      az_("az", 0) {
  if (opt.dt <= 0)
    throw std::invalid_argument("Engine: dt must be positive");
  dt2_ = Scalar(opt.dt * opt.dt);
  opt_.kernel = resolve_kernel_family<Space>(opt.kernel);
  use_stencil_ = med.rep == Representation::Uniform && !opt.force_spring_kernel;
  if (opt_.subdomain) {
    // Every rank alike, or neighbours would wait on different channels (a
    // box of 4 points next to one of 6 hung so): only if every box has rows
    // two or more away from its faces.
    const Decomposition &d = opt_.subdomain->decomposition;
    overlap_halo_ = opt_.subdomain->split(0) || opt_.subdomain->split(1);
    for (int cx = 0; cx < d.dims[0]; ++cx)
      for (int cy = 0; cy < d.dims[1]; ++cy) {
        const Box b = box_of(d, {cx, cy, 0});
        overlap_halo_ = overlap_halo_ && b.points[0] > 4 && b.points[1] > 4;
      }
  }
  build_medium(med);
  build_boundaries(med);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::require_site(const std::array<int, 3> &p, const char *who,
                                         bool halo) const {
  const int h = halo ? 2 : 0;
  const bool inside =
      p[0] >= -h && p[0] < L_.nx + h && p[1] >= -h && p[1] < L_.ny + h && p[2] >= 0 && p[2] < L_.nz;
  if (!inside || ((p[0] + p[1] + p[2]) & 1) != 0)
    throw std::invalid_argument(std::string("Engine::") + who + ": (" + std::to_string(p[0]) + "," +
                                std::to_string(p[1]) + "," + std::to_string(p[2]) +
                                ") is not a lattice site (needs i + j + k even, inside the grid)");
}

template <class Scalar, class Space>
int Engine<Scalar, Space>::add_source(const std::vector<SiteForce> &forces) {
  // One entry per site: inject adds in parallel, so a repeated site would race.
  std::map<int, std::array<double, 3>> merged;
  for (const auto &f : forces) {
    require_site(f.site, "add_source");
    auto &acc = merged[L_.index(f.site[0], f.site[1], FccLayout::m_of(f.site[2]))];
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
    const double g = damping_host_.empty() ? 0.0 : damping_host_[idx];
    for (int c = 0; c < 3; ++c)
      hw(e, c) = Scalar(f[c] * opt_.dt * opt_.dt / mass_host_(idx) / (1.0 + g));
    ++e;
  }
  Kokkos::deep_copy(s.site, hs);
  Kokkos::deep_copy(s.w, hw);
  sources_.push_back(s);
  return int(sources_.size()) - 1;
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::set_receivers(const std::vector<std::vector<SiteWeight>> &weights,
                                          int samples) {
  std::vector<int> ptr{0}, site;
  std::vector<double> w;
  const bool halo = opt_.subdomain.has_value();
  int reads_halo = 0;
  for (const auto &r : weights) {
    for (const auto &sw : r) {
      require_site(sw.site, "set_receivers", halo);
      reads_halo = reads_halo || sw.site[0] < 0 || sw.site[0] >= L_.nx || sw.site[1] < 0 ||
                   sw.site[1] >= L_.ny;
      site.push_back(L_.index(sw.site[0], sw.site[1], FccLayout::m_of(sw.site[2])));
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
  record_reads_halo_ = halo && max_over_ranks(reads_halo) != 0;
}

template <class Scalar, class Space> void Engine<Scalar, Space>::record(int sample) {
  if (record_reads_halo_)
    fill_halos();
  if (nrec_ == 0 || sample >= int(record_.extent(1)))
    return;
  auto ptr = rec_ptr_;
  auto site = rec_site_;
  auto w = rec_w_;
  auto rec = record_;
  auto ux = state_.ux, uy = state_.uy, uz = state_.uz;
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

template <class Scalar, class Space>
void Engine<Scalar, Space>::step(const std::vector<double> &amplitudes) {
  const Subdomain *sub = opt_.subdomain ? &*opt_.subdomain : nullptr;
  if (overlap_halo_) {
    // The first split axis's faces fly while the rows two or more away from
    // every face (which need no halo) are stepped; then the frame of rows
    // around them. Each row's arithmetic is the same as in one piece.
    const Field u[3] = {state_.ux, state_.uy, state_.uz};
    const int first = sub->split(1) ? 1 : 0;
    PendingFaces pending[3];
    for (int c = 0; c < 3; ++c) {
      fill_halo(u[c], 2);
      if (first == 0)
        fill_halo(u[c], 1); // y is not split: its periodic copy comes before x
      pending[c] = begin_halo(u[c], first, c);
    }
    run_kernel(Pass::Step, RowWindow{2, L_.nx - 2, 2, L_.ny - 2});
    for (int c = 0; c < 3; ++c) {
      end_halo(u[c], first, c, pending[c]);
      if (first == 1)
        fill_halo(u[c], 0); // x after y: its faces carry y's halo rows
    }
    for (const RowWindow &w :
         {RowWindow{0, 2, 0, -1}, RowWindow{L_.nx - 2, -1, 0, -1}, RowWindow{2, L_.nx - 2, 0, 2},
          RowWindow{2, L_.nx - 2, L_.ny - 2, -1}})
      run_kernel(Pass::Step, w);
  } else {
    fill_halos();
    run_kernel(Pass::Step);
  }
  if (pml_) {
    const Field u[3] = {state_.ux, state_.uy, state_.uz};
    const Field next[3] = {state_.px, state_.py, state_.pz};
    if (window_u_[0].extent(0) > 0) {
      fill_pml_window(u);
      pml_->apply(window_u_, next);
    } else {
      pml_->apply(u, next);
    }
  }
  for (std::size_t s = 0; s < sources_.size() && s < amplitudes.size(); ++s)
    inject(sources_[s], Scalar(amplitudes[s]));
  state_.swap_levels();
  ++step_;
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
  if (opt_.subdomain) {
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
  if (opt_.subdomain) {
    // The largest over the boxes (the first rank's on a tie), in grid indices.
    const auto &o = opt_.subdomain->box.origin;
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

template <class Scalar, class Space>
void Engine<Scalar, Space>::inject(const SourceDev &s, Scalar amp) {
  auto site = s.site;
  auto w = s.w;
  auto px = state_.px, py = state_.py, pz = state_.pz;
  Kokkos::parallel_for(
      "dlm::source", Kokkos::RangePolicy<Space>(0, int(site.extent(0))), KOKKOS_LAMBDA(int e) {
        px(site(e)) += amp * w(e, 0);
        py(site(e)) += amp * w(e, 1);
        pz(site(e)) += amp * w(e, 2);
      });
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
  fill_halo(state_.ux);
  fill_halo(state_.uy);
  fill_halo(state_.uz);
}

template <class Scalar, class Space> void Engine<Scalar, Space>::fill_halo(Field f) {
  for (int axis : {2, 1, 0})
    fill_halo(f, axis);
}

template <class Scalar, class Space> void Engine<Scalar, Space>::fill_halo(Field f, int axis) {
  const FccLayout L = L_;
  if (axis == 2 && opt_.periodic[2]) {
    Kokkos::parallel_for(
        "dlm::halo_z", Kokkos::MDRangePolicy<Space, Kokkos::Rank<2>>({0, 0}, {L.nx, L.ny}),
        KOKKOS_LAMBDA(int i, int j) {
          f(L.index(i, j, 0)) = f(L.index(i, j, L.nz / 2));
          f(L.index(i, j, L.nz / 2 + 1)) = f(L.index(i, j, 1));
        });
  }
  if (axis == 1 && opt_.subdomain && opt_.subdomain->split(1)) {
    exchange_halo(f, 1);
  } else if (axis == 1 && opt_.periodic[1]) {
    Kokkos::parallel_for(
        "dlm::halo_y", Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {L.nx, 2, L.nzh}),
        KOKKOS_LAMBDA(int i, int h, int m) {
          f(L.index(i, -2 + h, m)) = f(L.index(i, L.ny - 2 + h, m));
          f(L.index(i, L.ny + h, m)) = f(L.index(i, h, m));
        });
  }
  if (axis == 0 && opt_.subdomain && opt_.subdomain->split(0)) {
    exchange_halo(f, 0);
  } else if (axis == 0 && opt_.periodic[0]) {
    Kokkos::parallel_for(
        "dlm::halo_x",
        Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {2, L.ny + 4, L.nzh}),
        KOKKOS_LAMBDA(int h, int jp, int m) {
          const int j = jp - 2; // MDRange bounds must be non-negative
          f(L.index(-2 + h, j, m)) = f(L.index(L.nx - 2 + h, j, m));
          f(L.index(L.nx + h, j, m)) = f(L.index(h, j, m));
        });
  }
}

// One axis's halo from the neighbouring ranks (HaloFace::rows_of). The
// faces are packed on the device and sent from it when MPI takes device
// pointers, from host copies otherwise. `slot` (one per field in flight)
// picks the buffers and the message channel.
template <class Scalar, class Space>
PendingFaces Engine<Scalar, Space>::begin_halo(Field f, int axis, int slot) {
  const HaloFace hf = HaloFace::rows_of(L_, axis);
  const std::size_t per =
      2 * std::max(HaloFace::rows_of(L_, 0).face, HaloFace::rows_of(L_, 1).face);
  faces_.ensure(3 * per, !kHostSpace<Space>);
  return begin_faces(f, hf, faces_, slot * per, 3 * axis + slot);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::end_halo(Field f, int axis, int slot, PendingFaces &pending) {
  const std::size_t per =
      2 * std::max(HaloFace::rows_of(L_, 0).face, HaloFace::rows_of(L_, 1).face);
  end_faces(f, HaloFace::rows_of(L_, axis), faces_, slot * per, pending);
}

template <class Scalar, class Space>
PendingFaces Engine<Scalar, Space>::begin_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b,
                                                std::size_t at, int channel) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t face = hf.face;
  const Field snd = Kokkos::subview(b.send, std::make_pair(at, at + 2 * face));
  Kokkos::parallel_for(
      "dlm::halo_pack",
      Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {hf.width, hf.rows, hf.nzh}),
      KOKKOS_LAMBDA(int h, int r, int m) {
        snd(hf.q(h, r, m)) = f(hf.slot(hf.inset + h, r, m)); // the rows inside the low face
        snd(face + hf.q(h, r, m)) = f(hf.slot(hf.inset + hf.n - hf.width + h, r, m)); // high
      });
  Space().fence();
  const auto &nb = opt_.subdomain->neighbour;
  Scalar *s = b.send.data() + at, *r = b.recv.data() + at;
  if constexpr (!kHostSpace<Space>) {
    if (!device_aware_mpi()) {
      Kokkos::deep_copy(Kokkos::subview(b.send_host, std::make_pair(at, at + 2 * face)), snd);
      s = b.send_host.data() + at;
      r = b.recv_host.data() + at;
    }
  }
  PendingFaces p = post_faces(channel, nb[2 * hf.axis], nb[2 * hf.axis + 1], s, s + face, r,
                              r + face, face * sizeof(Scalar));
  halo_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::end_faces(Field f, const HaloFace &hf, FaceBuffers<Field> &b,
                                      std::size_t at, PendingFaces &pending) {
  const auto t0 = std::chrono::steady_clock::now();
  pending.wait();
  const std::size_t face = hf.face;
  const Field rcv = Kokkos::subview(b.recv, std::make_pair(at, at + 2 * face));
  if constexpr (!kHostSpace<Space>) {
    if (!device_aware_mpi())
      Kokkos::deep_copy(rcv, Kokkos::subview(b.recv_host, std::make_pair(at, at + 2 * face)));
  }
  const auto &nb = opt_.subdomain->neighbour;
  const bool lo = nb[2 * hf.axis] >= 0, hi = nb[2 * hf.axis + 1] >= 0;
  Kokkos::parallel_for(
      "dlm::halo_unpack",
      Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {hf.width, hf.rows, hf.nzh}),
      KOKKOS_LAMBDA(int h, int r, int m) {
        if (lo)
          f(hf.slot(hf.inset - hf.width + h, r, m)) = rcv(hf.q(h, r, m));
        if (hi)
          f(hf.slot(hf.inset + hf.n + h, r, m)) = rcv(face + hf.q(h, r, m));
      });
  Space().fence();
  halo_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class Scalar, class Space> void Engine<Scalar, Space>::fill_pml_window(const Field u[3]) {
  const FccLayout L = L_, W = window_L_;
  const int ei = window_inset_[0], ej = window_inset_[1];
  // The box and, on axes not split, the engine's halo rows (walls, periodic
  // copies) as they are; the split axes' wider halo comes from the ranks.
  const int i0 = ei > 0 ? 0 : -2, i1 = ei > 0 ? L.nx : L.nx + 2;
  const int j0 = ej > 0 ? 0 : -2, j1 = ej > 0 ? L.ny : L.ny + 2;
  for (int c = 0; c < 3; ++c) {
    const Field from = u[c], to = window_u_[c];
    Kokkos::parallel_for(
        "dlm::pml_window_copy",
        Kokkos::MDRangePolicy<Space, Kokkos::Rank<3>>({0, 0, 0}, {i1 - i0, j1 - j0, L.nzh}),
        KOKKOS_LAMBDA(int i, int j, int m) {
          to(W.index(i + i0 + ei, j + j0 + ej, m)) = from(L.index(i + i0, j + j0, m));
        });
  }
  const int width = kPmlReach; // the window's own halo rows are not read
  const HaloFace fy(W, 1, width, ej, ei > 0 ? ei : -2, ei > 0 ? ei + L.nx : L.nx + 2),
      fx(W, 0, width, ei, -2, W.ny + 2);
  window_faces_.ensure(3 * 2 * std::max(fx.face, fy.face), !kHostSpace<Space>);
  // y first, then x over every j with y's rows (edges and corners follow).
  for (const HaloFace *hf : {&fy, &fx}) {
    if (!opt_.subdomain->split(hf->axis))
      continue;
    PendingFaces pending[3];
    const std::size_t per = 2 * hf->face;
    for (int c = 0; c < 3; ++c)
      pending[c] = begin_faces(window_u_[c], *hf, window_faces_, c * per, 6 + 3 * hf->axis + c);
    for (int c = 0; c < 3; ++c)
      end_faces(window_u_[c], *hf, window_faces_, c * per, pending[c]);
  }
}

template <class Scalar, class Space> void Engine<Scalar, Space>::exchange_halo(Field f, int axis) {
  PendingFaces p = begin_halo(f, axis, 0);
  end_halo(f, axis, 0, p);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::build_medium(const SiteMedium &in) {
  const std::size_t n = L_.padded_size();
  // Halo slots take the medium of their periodic image or nearest site.
  // A decomposed run's slice has them already (the whole grid's values).
  SiteMedium med = in;
  if (!opt_.subdomain)
    for (int i = -2; i < L_.nx + 2; ++i)
      for (int j = -2; j < L_.ny + 2; ++j)
        for (int m = 0; m < L_.nzh; ++m) {
          const std::size_t dst = L_.index(i, j, m), src = halo_source(L_, opt_.periodic, i, j, m);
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
    const std::uint8_t code = opt_.free_surface ? surface_code(L_, s) : kBelow;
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
    if (opt_.free_surface) {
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

template <class Scalar, class Space> const char *Engine<Scalar, Space>::absorber() const {
  if (pml_)
    return "PML";
  for (int f = 0; f < 6; ++f)
    if (opt_.absorbing[f] > 0 && opt_.absorbing_eta_max > 0)
      return "sponge";
  return "none";
}

template <class Scalar, class Space>
std::vector<Scalar> Engine<Scalar, Space>::absorber_memory() const {
  if (!pml_)
    return {};
  return pml_memory_map_ ? pml_memory_map_->gather(pml_->memory()) : pml_->memory();
}

template <class Scalar, class Space>
std::size_t Engine<Scalar, Space>::absorber_memory_size() const {
  if (!pml_)
    return 0;
  return pml_memory_map_ ? pml_memory_map_->size() : pml_->memory_size();
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::set_absorber_memory(const std::vector<Scalar> &m) {
  if (!pml_) {
    if (!m.empty())
      throw std::invalid_argument("Engine::set_absorber_memory: this engine has no PML");
    return;
  }
  pml_->set_memory(pml_memory_map_ ? pml_memory_map_->pick(m) : m);
}

template <class Scalar, class Space>
void Engine<Scalar, Space>::build_boundaries(const SiteMedium &med) {
  const std::size_t n = L_.padded_size();
  bool any = false;
  for (int f = 0; f < 6; ++f)
    any = any || opt_.absorbing[f] > 0;
  std::optional<PmlTables<Scalar>> pml_tables;
  std::optional<OctahedralPmlTables<Scalar>> octahedral;
  double pml_tables_multiaxial = 0;
  if (any && opt_.pml) {
    std::string unavailable, octahedral_reason;
    // Each rank builds the positions of its window (PmlWindow).
    std::optional<PmlWindow> window;
    if (opt_.subdomain) {
      const Subdomain &sub = *opt_.subdomain;
      window = PmlWindow{sub.decomposition.global, sub.box,
                         PmlWindow::widen(sub.box, sub.decomposition.global)};
    }
    try {
      const SiteMedium *layer_med = &med;
      PmlProfile prof;
      if (window) {
        if (!opt_.pml_window_medium)
          throw PmlUnavailable("this run gave no medium for the PML's window");
        prof.window = window;
        layer_med = opt_.pml_window_medium.get();
      }
      prof.thickness = opt_.absorbing;
      prof.d0 = opt_.pml_d0;
      prof.alpha_max = opt_.pml_alpha;
      prof.alpha_floor = opt_.pml_alpha_floor;
      prof.power = opt_.pml_power;
      prof.anisotropic = opt_.pml_anisotropic;
      prof.form = opt_.pml_form;
      prof.multiaxial = opt_.pml_multiaxial;
      prof.surface_multiaxial = opt_.pml_surface_multiaxial;
      prof.periodic = opt_.periodic;
      prof.free_surface = opt_.free_surface;
      if (prof.form == PmlForm::Octahedral) {
        // Where the octahedral form cannot run, the positive form may.
        try {
          octahedral = build_octahedral_pml<Scalar>(*layer_med, opt_.dt, prof);
        } catch (const PmlUnavailable &e) {
          if (!opt_.pml_positive_fallback)
            throw;
          octahedral_reason = e.what();
          prof.form = PmlForm::PositiveSprings;
          prof.multiaxial = EngineOptions{}.pml_multiaxial;
        }
      }
      if (!octahedral) {
        pml_tables = build_pml<Scalar>(*layer_med, opt_.dt, prof);
        pml_tables_multiaxial = prof.multiaxial;
      }
    } catch (const PmlUnavailable &e) {
      // Neither form: both reasons (the octahedral one says what holds).
      unavailable = e.what();
      if (!octahedral_reason.empty())
        unavailable += "; and the octahedral form: " + octahedral_reason;
    }
    if (opt_.subdomain) {
      // Collective: the ranks fall back together, and only if they all saw
      // the same one medium in their layers is it the whole grid's one.
      const auto media =
          share_doubles(pml_tables ? pml_tables->layer_medium : std::vector<double>{});
      const std::vector<double> *first = nullptr;
      double norm = 0; // of the first rank's medium, the others' reference
      for (const auto &x : media) {
        if (x.empty())
          continue; // no position with springs in this rank's window
        if (!first) {
          first = &x;
          for (double c : x)
            norm = std::max(norm, std::abs(c));
        }
        bool same = x.size() == first->size();
        for (std::size_t g = 0; same && g < x.size(); ++g)
          same = std::abs(x[g] - (*first)[g]) <= 1e-9 * norm;
        if (!same)
          unavailable = "the PML needs one uniform medium in its layers and the 3 sites inside "
                        "them, and the ranks' layers hold more than one";
      }
      unavailable = first_message(unavailable);
    }
    if (!unavailable.empty()) {
      if (!(opt_.pml_fallback_eta_max > 0))
        throw std::invalid_argument(std::string("boundary.absorber: \"pml\" is not available: ") +
                                    unavailable + "; allowed there: \"sponge\"");
      pml_tables.reset();
      octahedral.reset();
      absorber_note_ = unavailable;
      opt_.pml = false;
      opt_.absorbing_eta_max = opt_.pml_fallback_eta_max;
    } else if (window) {
      const Box &w = window->window;
      window_L_ = FccLayout(w.points[0], w.points[1], w.points[2]);
      for (int a = 0; a < 2; ++a)
        window_inset_[a] = window->own.origin[a] - w.origin[a];
      for (int c = 0; c < 3; ++c)
        window_u_[c] = Field("dlm::pml::window_u", window_L_.padded_size());
    }
  }
  opt_.pml_window_medium.reset(); // built for the layers only
  // With a PML as well, the sponge damps what the PML's stretching leaves bare
  // (perf/RESULTS.md, "Absorbing layers").
  if (any && opt_.absorbing_eta_max > 0) {
    damping_host_.assign(n, 0.0);
    // The whole grid's profile (a decomposed run's box sits at its origin).
    std::array<int, 3> np{L_.nx, L_.ny, L_.nz}, o{0, 0, 0};
    if (opt_.subdomain) {
      np = opt_.subdomain->decomposition.global;
      o = opt_.subdomain->box.origin;
    }
    for (int i = 0; i < L_.nx; ++i)
      for (int j = 0; j < L_.ny; ++j)
        for (int m = 1; m <= L_.nz / 2; ++m) {
          const int k = FccLayout::k_of(i, j, m);
          const int c[3] = {o[0] + i, o[1] + j, o[2] + k};
          double eta = 0.0;
          for (int ax = 0; ax < 3; ++ax) {
            // quadratic profile, 0 at the inner edge, eta_max at the grid edge
            const int tlo = opt_.absorbing[2 * ax], thi = opt_.absorbing[2 * ax + 1];
            if (tlo > 0 && c[ax] < tlo) {
              const double d = double(tlo - c[ax]) / tlo;
              eta = std::max(eta, opt_.absorbing_eta_max * d * d);
            }
            if (thi > 0 && c[ax] > np[ax] - 1 - thi) {
              const double d = double(c[ax] - (np[ax] - 1 - thi)) / thi;
              eta = std::max(eta, opt_.absorbing_eta_max * d * d);
            }
          }
          damping_host_[L_.index(i, j, m)] = 0.5 * eta * opt_.dt;
        }
    auto g = detail::to_device<Field>("damping", damping_host_);
    stencil_.damping.g = g;
    springs_.damping.g = g;
    // The damped update divides the force by 1 + g; the PML's force
    // difference must be divided too, or the layer's operator is the
    // stretched one plus g (f~ - f), no longer matched (test_pml "a sponge
    // in the PML's layers divides ...").
    if (pml_tables)
      for (std::size_t t = 0; t < pml_tables->corrected_slot.size(); ++t)
        pml_tables->dt2_over_m[t] /=
            1.0 + damping_host_[std::size_t(pml_tables->corrected_slot[t])];
    if (octahedral) // its profiles are per axis, its dt^2 / m one number
      throw std::invalid_argument("the octahedral PML takes no sponge in its layers");
  }
  if (octahedral) {
    pml_ = std::make_shared<OctahedralPml<Scalar, Space>>(*octahedral, opt_.kernel);
    pml_multiaxial_ = octahedral->multiaxial;
    pml_multiaxial_need_ = octahedral->need;
  }
  if (pml_tables) {
    pml_multiaxial_ = pml_tables_multiaxial;
    if (opt_.subdomain) // collective, as the decision above
      pml_memory_map_.emplace(pml_tables->arm_key, pml_tables->arm_owned, pml_tables->corrected);
    pml_ = std::make_shared<PmlPasses<Scalar, Space>>(std::move(*pml_tables));
  }
  if (opt_.free_surface) {
    Kokkos::View<std::uint8_t *, Mem> present("present", n);
    auto h = Kokkos::create_mirror_view(present);
    for (std::size_t s = 0; s < n; ++s)
      h(s) = surface_code(L_, s);
    Kokkos::deep_copy(present, h);
    springs_.present = present;
  }
}

} // namespace dlm
