#include "dlm/run/run.hpp"

#include "dlm/engine/blow_up.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/engine/flush_subnormals.hpp"
#include "dlm/io/checkpoint.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/io/output.hpp"
#include "dlm/io/parallel_volume.hpp"
#include "dlm/io/segy.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/parallel/decomposition.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/run/operator_limit.hpp"
#include "dlm/run/plan.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <sys/stat.h>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>

namespace dlm {

namespace {

// Cubic-grid value at (i, j, k): the site itself, or for a point of odd
// parity the mean of its (up to 6) face neighbours, which are sites. In
// double: the output stores it in the run's own precision.
// (i, j, k) in the whole grid G; u on the layout L of the box from `o` (its
// halo filled), or on G itself.
template <class H>
double cubic_value(const FccLayout &L, const H &u, int i, int j, int k, const FccLayout &G,
                   const std::array<int, 3> &o = {0, 0, 0}) {
  if (((i + j + k) & 1) == 0)
    return double(u(L.index(i - o[0], j - o[1], FccLayout::m_of(k))));
  double sum = 0;
  int n = 0;
  const int c[3] = {i, j, k}, np[3] = {G.nx, G.ny, G.nz};
  for (int ax = 0; ax < 3; ++ax)
    for (int s : {-1, 1}) {
      int q[3] = {c[0], c[1], c[2]};
      q[ax] += s;
      if (q[ax] < 0 || q[ax] >= np[ax])
        continue;
      sum += u(L.index(q[0] - o[0], q[1] - o[1], FccLayout::m_of(q[2])));
      ++n;
    }
  return sum / n;
}

// Values in the run's precision: a float run stores float32 (rounded once,
// here), a double run float64.
template <class Scalar> auto in_precision(const std::vector<double> &v) {
  if constexpr (sizeof(Scalar) == 8)
    return v;
  else
    return std::vector<float>(v.begin(), v.end());
}

// SIGINT / SIGTERM during a run: the handler only records the signal; the
// time loop checks it after each step.
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

struct SignalGuard {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  SignalGuard() {
    g_signal = 0;
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~SignalGuard() {
    std::signal(SIGINT, old_int == SIG_ERR ? SIG_DFL : old_int);
    std::signal(SIGTERM, old_term == SIG_ERR ? SIG_DFL : old_term);
  }
  SignalGuard(const SignalGuard &) = delete;
  SignalGuard &operator=(const SignalGuard &) = delete;
};

// The numbers of a scene that a checkpoint must match to be continued, as
// "name=value;" items (output folder, prefix and checkpoint keys may change).
std::string scene_key(const Scene &scene, const SceneMedium &sm, double dt, long nsteps,
                      int scalar_bytes) {
  const GridSpec &g = scene.grid;
  std::string k =
      fmt::format("scalar={};representation={};points={};spacing={:.17g};origin={:.17g};"
                  "periodic={};dt={:.17g};steps={};dt_max={:.17g};vp_max={:.17g};"
                  "media={};free_surface={};",
                  scalar_bytes, to_string(sm.sites.rep), fmt::join(g.points, ","), g.spacing,
                  fmt::join(g.origin, ","), fmt::join(g.periodic, ","), dt, nsteps, sm.dt_max,
                  sm.vp_max, sm.summary, scene.free_surface);
  k += fmt::format("absorber={},{:.17g};",
                   scene.absorbing.absorber == Absorber::Pml ? "pml" : "sponge",
                   scene.absorbing.reflection);
  k += fmt::format("absorbing={},{:.17g},{};", scene.absorbing.thickness, scene.absorbing.strength,
                   fmt::join(scene.absorbing.faces, ","));
  for (std::size_t q = 0; q < scene.sources.size(); ++q) {
    const SourceSpec &src = scene.sources[q];
    k +=
        fmt::format("source{}={:.17g},{:.17g},{},{:.17g},{:.17g};", q, fmt::join(src.position, ","),
                    src.amplitude, int(src.wavelet), src.f0, src.t0.value_or(-1.0));
  }
  k += fmt::format("receivers={};receiver_every={};energy_every={};", scene.receivers.size(),
                   scene.output.receiver_every, scene.output.energy_every);
  for (std::size_t q = 0; q < scene.receivers.size(); ++q)
    k += fmt::format("receiver{}={:.17g};", q, fmt::join(scene.receivers[q].position, ","));
  k += fmt::format("snapshots={:.17g}|{}|{}|{:.17g}|{};", fmt::join(scene.snapshots.times, ","),
                   fmt::join(scene.snapshots.planes, ","), fmt::join(scene.snapshots.fields, ","),
                   fmt::join(scene.snapshots.through, ","), scene.snapshots.volume);
  return k;
}

// The first item of two scene keys that differs, as "checkpoint X, scene Y".
std::string key_difference(const std::string &a, const std::string &b) {
  std::size_t p = 0;
  while (p < a.size() && p < b.size()) {
    const std::size_t ea = a.find(';', p), eb = b.find(';', p);
    const std::string ia = a.substr(p, ea - p), ib = b.substr(p, eb - p);
    if (ia != ib)
      return "checkpoint " + ia + ", this scene " + ib;
    if (ea == std::string::npos || eb == std::string::npos)
      break;
    p = ea + 1;
  }
  return "checkpoint " + a.substr(p) + ", this scene " + b.substr(p);
}

// A checkpoint `c` read from `restart` continues this scene, or InputError.
void check_checkpoint(const Checkpoint &c, const std::string &restart, const std::string &key,
                      const FccLayout &Lg, long nsteps, std::size_t nr3, int samples,
                      std::size_t scalar_bytes) {
  const std::string where = "restart: checkpoint '" + restart + "'";
  if (c.scalar_bytes != int(scalar_bytes))
    throw InputError(fmt::format("{} holds {}-byte scalars; allowed: a checkpoint of this scene "
                                 "at precision = \"{}\" ({}-byte scalars)",
                                 where, c.scalar_bytes, scalar_bytes == 4 ? "float" : "double",
                                 scalar_bytes));
  if (c.dims != std::array<long long, 3>{Lg.nx, Lg.ny, Lg.nz} ||
      c.padded_size != (long long)Lg.padded_size())
    throw InputError(fmt::format("{} has grid points [{}]; allowed: a checkpoint of this scene "
                                 "(grid points [{}, {}, {}])",
                                 where, fmt::join(c.dims, ", "), Lg.nx, Lg.ny, Lg.nz));
  if (c.scene_key != key)
    throw InputError(where + " was written for a different scene (" + c.scene + ": " +
                     key_difference(c.scene_key, key) +
                     "); allowed: a checkpoint of the same scene (only output.folder, "
                     "output.prefix and the checkpoint keys may change)");
  if (c.step < 0 || c.step > nsteps)
    throw InputError(
        fmt::format("{} is at step {}; allowed: 0 .. {} steps", where, c.step, nsteps));
  if (std::size_t(c.rec_rows) != nr3 || (nr3 > 0 && c.rec_cols != samples))
    throw InputError(fmt::format("{} holds receiver samples [{}][{}]; allowed: [{}][{}]", where,
                                 c.rec_rows, c.rec_cols, nr3, samples));
}

// The sources' near-source displacement, and a refusal where the run's
// arithmetic would overflow (README, "Bad input").
//
// A point force F (N) spread over the sites around it gives at its own site
// about the static u = F / (4 pi mu a), the continuum's F / (4 pi mu r) at
// r = a (homogeneous_iso, a 20 Hz Ricker: the peak |u| is 0.9 x this); a
// moment tensor M (N m) about |M| / (4 pi mu a^2), |M| its Frobenius norm
// (>= its largest eigenvalue, the scalar moment's bound). mu is the
// slowest shear modulus at the source's site (the smallest Christoffel
// eigenvalue over 200 directions), and the estimate is scaled by the time
// function's peak (1 for a Ricker, max |v| of a file). Linear in the
// amplitude; the sources' estimates are added (they may superpose).
//
// The largest products of u that the run forms are the energy's
// (engine.tpp, energy(): KokkosBlas::dot of u and the accelerations, each
// product formed in the run's scalar, the sum returned in it), about
// lambda_max |u|^2 with lambda_max = (2/dt_max)^2 the lattice's top
// eigenvalue. They overflow above u_over = sqrt(range / lambda_max), range
// FLT_MAX or DBL_MAX; the run is refused when the estimate exceeds u_over / 4
// (products within 1/16 of the range). homogeneous_iso in float (a = 5 m,
// vs 1730 m/s, rho 2400): u_over = 1.6e16 m, a force up to 1.8e27 N; the
// run itself first overflows between 1.5e28 and 2e28 N (measured).
struct SourceDisplacement {
  std::vector<double> u;        // per source, m
  std::vector<double> mu;       // Pa
  double total = 0, over = 0.0; // m
};

double slowest_shear_modulus(const Coefficients &c, double spacing) {
  Medium m;
  m.C = StiffnessInversion(spacing).reconstruct(c);
  m.rho = 1.0; // then the Christoffel velocities squared are the moduli
  double mu = INFINITY;
  for (const Vec3 &n : sphere_directions(200)) {
    const Vec3 v = christoffel_velocities(m, n);
    mu = std::min(mu, v.minCoeff() * v.minCoeff());
  }
  return mu;
}

// `site[q]`: source q's main site (grid indices); collective with a subdomain.
SourceDisplacement source_displacement(const Scene &scene, const SceneMedium &sm,
                                       const std::vector<std::array<int, 3>> &site,
                                       int scalar_bytes) {
  const double a = scene.grid.spacing;
  const std::size_t ns = scene.sources.size();
  SourceDisplacement d;
  std::vector<double> mu(ns, INFINITY);
  const std::optional<Subdomain> &sub = sm.subdomain;
  const std::array<int, 3> o = sub ? sub->box.origin : std::array<int, 3>{0, 0, 0};
  for (std::size_t q = 0; q < ns; ++q) {
    const auto &p = site[q];
    if (sub && !(sub->box.owns(0, p[0]) && sub->box.owns(1, p[1])))
      continue;
    const std::size_t s = sm.sites.layout.index(p[0] - o[0], p[1] - o[1], FccLayout::m_of(p[2]));
    mu[q] = slowest_shear_modulus(sm.sites.coefficients_at(s), a);
  }
  const std::vector<double> all = gather_all(mu); // the owner's, on every rank
  for (std::size_t r = 0; r < all.size(); ++r)
    mu[r % ns] = std::min(mu[r % ns], all[r]);
  d.mu = mu;
  for (std::size_t q = 0; q < ns; ++q) {
    const SourceSpec &src = scene.sources[q];
    double peak = 1.0;
    if (src.wavelet != SourceSpec::Wavelet::Ricker) {
      peak = 0.0;
      for (double v : src.file_v)
        peak = std::max(peak, std::abs(v));
    }
    double g;
    if (src.kind == SourceSpec::Kind::PointForce) {
      g = 1.0 / (4 * M_PI * mu[q] * a);
    } else {
      const auto &M = src.moment;
      const double norm = std::sqrt(M[0] * M[0] + M[1] * M[1] + M[2] * M[2] +
                                    2 * (M[3] * M[3] + M[4] * M[4] + M[5] * M[5]));
      g = norm / (4 * M_PI * mu[q] * a * a);
    }
    d.u.push_back(std::abs(src.amplitude) * peak * g);
    d.total += d.u.back();
  }
  const double lambda = 4.0 / (sm.dt_max * sm.dt_max);
  d.over = std::sqrt((scalar_bytes == 4 ? double(FLT_MAX) : DBL_MAX) / lambda);
  return d;
}

void refuse_overflowing_sources(const Scene &scene, const SourceDisplacement &d, int scalar_bytes) {
  const double allowed_u = d.over / 4;
  if (!(d.total > allowed_u))
    return;
  std::size_t q = 0;
  for (std::size_t r = 1; r < d.u.size(); ++r)
    if (d.u[r] > d.u[q])
      q = r;
  const SourceSpec &src = scene.sources[q];
  const bool force = src.kind == SourceSpec::Kind::PointForce;
  const std::string unit = force ? "N" : "N m", prec = scalar_bytes == 4 ? "float" : "double";
  const bool alone = d.u.size() == 1 || d.total == d.u[q];
  throw InputError(fmt::format(
      "source[{}].amplitude: {:g} {} gives a near-source displacement of about {:.3g} m{} ({}, "
      "mu = {:.3g} Pa the slowest shear modulus there, a = {:g} m), and in {} the energy's "
      "products (about (2/dt_max)^2 |u|^2) overflow above |u| = {:.3g} m; allowed: |amplitude| "
      "<= {:.3g} {}{} for this medium, spacing and precision (a quarter of that |u|); remedy: "
      "{}",
      q, src.amplitude, unit, d.u[q],
      alone ? "" : fmt::format(" ({:.3g} m with the others)", d.total),
      force ? "F / (4 pi mu a)" : "|M| / (4 pi mu a^2)", d.mu[q], scene.grid.spacing, prec, d.over,
      std::abs(src.amplitude) * allowed_u / d.total, unit,
      alone ? "" : " with the other sources scaled alike",
      scalar_bytes == 4 ? "lattice.precision = \"double\" or a smaller amplitude (the "
                          "displacements scale with it)"
                        : "a smaller amplitude (the displacements scale with it)"));
}

std::string eta(double s) {
  if (!std::isfinite(s))
    return "?";
  const int t = int(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60)
                   : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

// What the layers are, in a line; when the PML fell back to the sponge, why
// (engine/perfectly_matched.hpp, PmlUnavailable).
template <class E> std::string absorber_line(const Scene &scene, const E &eng) {
  const AbsorbingSpec &A = scene.absorbing;
  static const char *names[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};
  std::vector<std::string> faces;
  for (int f = 0; f < 6; ++f)
    if (A.faces[f] && !scene.grid.periodic[f / 2])
      faces.push_back(names[f]);
  if (faces.empty() || A.thickness == 0)
    return "absorbing layers: none\n";
  const double strength = A.strength > 0 ? A.strength : kDefaultAbsorbingStrength;
  const std::string where = fmt::format("{} sites on {}", A.thickness, fmt::join(faces, " "));
  if (std::string(eng.absorber()) == "PML") {
    const std::string multi =
        eng.pml_multiaxial() > 0
            ? fmt::format(", multi-axial damping {:.3g} (over this medium a layer grows below "
                          "{:.3g}; it echoes more than a matched one at oblique incidence)",
                          eng.pml_multiaxial(), eng.pml_multiaxial_need())
            : "";
    return fmt::format("absorbing layers: PML, {} (theoretical reflection {:g}){}\n", where,
                       A.reflection, multi);
  }
  if (!eng.absorber_note().empty()) {
    // A sponge as thin as a PML echoes several times more than the default
    // one (isotropic, 10 points per wavelength, normal incidence: P 2.3 %,
    // SH 6.2 % over 12 sites against 0.19 % and 0.71 % over 30).
    const std::string thin =
        A.thickness < kDefaultAbsorbingThickness
            ? fmt::format(" (a sponge of {} sites echoes up to 10x more than the default one "
                          "of {}: boundary.absorber = \"sponge\" with its default thickness "
                          "absorbs better)",
                          A.thickness, kDefaultAbsorbingThickness)
            : "";
    return fmt::format("absorbing layers: sponge (strength {:g}), {}, instead of the PML asked "
                       "for: {}; expect larger echoes{} (README, \"Boundaries\")\n",
                       strength, where, eng.absorber_note(), thin);
  }
  return fmt::format("absorbing layers: sponge (strength {:g}), {}\n", strength, where);
}

template <class Scalar>
RunResult run_with(const Scene &scene, const SceneMedium &sm, double dt, std::ostream &log,
                   const std::string &restart, long stop_after_step, const AccuracyPlan &plan,
                   const std::string &accuracy_warning) {
  using Space = Kokkos::DefaultExecutionSpace;
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  // More than one rank: this rank steps its box of the grid (README,
  // "Running on many processes"); rank 0 writes every output.
  const int nranks = world_size(), me = world_rank();
  const bool root = me == 0;
  EngineOptions opt = scene_engine_options(scene, sm.vp_max, dt);
  const std::optional<Subdomain> &sub = sm.subdomain; // sm.sites is its box
  opt.grid.subdomain = sub;
  if (sub && opt.absorber.pml.on) {
    // The PML's passes read its window: the box widened on its split axes
    // (engine/perfectly_matched.hpp, PmlWindow). Collective, as sm's build.
    Subdomain wide = *sub;
    wide.box = PmlWindow::widen(sub->box, sub->decomposition.global);
    opt.absorber.pml.window_medium =
        std::make_shared<const SiteMedium>(build_scene_medium(scene, wide).sites);
  }
  Engine<Scalar, Space> eng(sm.sites, opt);
  const long nsteps = long(std::ceil(scene.time.duration / dt - 1e-9));
  const FccLayout &L = eng.layout();
  const FccLayout &Lg = sm.grid;
  const std::array<int, 3> o = sub ? sub->box.origin : std::array<int, 3>{0, 0, 0};
  auto owns = [&](const std::array<int, 3> &p) {
    return !sub || (sub->box.owns(0, p[0]) && sub->box.owns(1, p[1]));
  };
  auto local = [&](std::array<int, 3> p) {
    for (int c = 0; c < 3; ++c)
      p[c] -= o[c];
    return p;
  };
  log << fmt::format("representation: {} ({} kernel, {} family), {:.1f} bytes per particle, {} "
                     "particles, {} steps of {:.4g} s on {} ({})\n",
                     to_string(sm.sites.rep),
                     !eng.uses_stencil()     ? "spring-gather"
                     : opt.grid.free_surface ? "stencil, spring-gather on the surface row"
                                             : "stencil",
                     to_string(eng.kernel_family()), sm.sites.bytes_per_particle(sizeof(Scalar)),
                     Lg.sites(), nsteps, dt, Space::name(),
                     sizeof(Scalar) == 4 ? "float" : "double");
  log << absorber_line(scene, eng);
  if (sub) {
    const auto &d = sub->decomposition;
    log << fmt::format("decomposed over {} ranks as [{}, {}, {}]: rank 0 holds [{}, {}, {}] of "
                       "the grid's [{}, {}, {}] points; volume snapshots and checkpoints {}\n",
                       nranks, d.dims[0], d.dims[1], d.dims[2], L.nx, L.ny, L.nz, Lg.nx, Lg.ny,
                       Lg.nz,
                       parallel_hdf5() ? "written by every rank (parallel HDF5)"
                                       : "gathered to rank 0 (no parallel HDF5 in this build)");
  }

  // Sources.
  double source_end = 0;
  std::vector<std::array<int, 3>> source_site; // each source's largest force, grid indices
  for (const auto &src : scene.sources) {
    std::vector<SiteForce> forces;
    if (src.kind == SourceSpec::Kind::PointForce) {
      for (const auto &sw : spread_weights(src.position, a, g.points, g.origin))
        forces.push_back(
            {sw.site,
             {src.amplitude * src.direction[0] * sw.w, src.amplitude * src.direction[1] * sw.w,
              src.amplitude * src.direction[2] * sw.w}});
    } else {
      std::array<double, 6> M = src.moment;
      for (auto &x : M)
        x *= src.amplitude;
      forces = moment_forces(src.position, M, a, g.points, g.origin);
    }
    std::size_t big = 0;
    for (std::size_t q = 1; q < forces.size(); ++q)
      if (std::hypot(forces[q].f[0], forces[q].f[1], forces[q].f[2]) >
          std::hypot(forces[big].f[0], forces[big].f[1], forces[big].f[2]))
        big = q;
    source_site.push_back(forces.empty() ? std::array<int, 3>{0, 0, 0} : forces[big].site);
    // Each site's force is injected by the rank that owns the site.
    std::vector<SiteForce> mine;
    for (const auto &f : forces)
      if (owns(f.site))
        mine.push_back({local(f.site), f.f});
    eng.add_source(mine);
    source_end = std::max(source_end, src.wavelet == SourceSpec::Wavelet::Ricker
                                          ? src.t0.value_or(1.2 / src.f0) + 1.5 / src.f0
                                          : (src.file_t.empty() ? 0.0 : src.file_t.back()));
  }
  auto amplitudes = [&](double t) {
    std::vector<double> amp;
    for (const auto &src : scene.sources)
      amp.push_back(src.wavelet == SourceSpec::Wavelet::Ricker
                        ? ricker(t, src.f0, src.t0.value_or(1.2 / src.f0))
                        : sampled(t, src.file_t, src.file_v));
    return amp;
  };

  // Receivers.
  const int every = std::max(1, scene.output.receiver_every);
  const int samples = int(nsteps / every) + 1;
  std::vector<std::vector<SiteWeight>> rw;
  for (const auto &r : scene.receivers)
    rw.push_back(spread_weights(r.position, a, g.points, g.origin));
  // A receiver is sampled by the rank owning the grid point below it, whose
  // halo holds the rest of its weights; `owner[r]` is that rank.
  std::vector<int> owner(rw.size(), 0);
  std::vector<std::vector<SiteWeight>> rw_mine;
  for (std::size_t r = 0; r < rw.size(); ++r) {
    if (sub) {
      std::array<int, 3> p;
      for (int c = 0; c < 3; ++c)
        p[c] = int(std::floor((scene.receivers[r].position[c] - g.origin[c]) / a));
      owner[r] = owner_of(sub->decomposition, p);
    }
    if (owner[r] != me)
      continue;
    rw_mine.push_back(rw[r]);
    for (auto &sw : rw_mine.back())
      sw.site = local(sw.site);
  }
  if (!rw.empty())
    eng.set_receivers(rw_mine, samples);
  // The receiver samples of every rank, in the scene's order, at rank 0
  // (a host array [3 * receiver + component][sample]); collective.
  auto all_recorded = [&] {
    auto mine = eng.recorded();
    using Host = decltype(mine);
    if (!sub)
      return mine;
    const auto *b = reinterpret_cast<const unsigned char *>(mine.data());
    const auto parts =
        gather_bytes(std::vector<unsigned char>(b, b + mine.size() * sizeof(Scalar)), 0);
    Host all("recorded", root ? 3 * rw.size() : 0, samples);
    if (root) {
      std::vector<std::size_t> next(nranks, 0); // next row of each rank's part
      for (std::size_t r = 0; r < rw.size(); ++r) {
        const int w = owner[r];
        const std::size_t row = next[w]++;
        std::memcpy(&all(3 * r, 0), parts[w].data() + 3 * row * samples * sizeof(Scalar),
                    3 * samples * sizeof(Scalar));
      }
    }
    return all;
  };
  // SEG-Y's 2-byte interval and count fields: refused now, not after the run.
  if (scene.output.segy) {
    if (rw.empty())
      throw InputError("output.segy: true, but the scene has no receivers; allowed: true with at "
                       "least one [[receiver]] (or receiver line or grid)");
    segy_interval_us(every * dt, samples, "output.segy");
  }
  // Amplitudes the arithmetic cannot hold (the same on every rank).
  const SourceDisplacement near_source =
      source_displacement(scene, sm, source_site, int(sizeof(Scalar)));
  refuse_overflowing_sources(scene, near_source, int(sizeof(Scalar)));
  // Outputs that cannot fit the free space: decided on rank 0.
  {
    std::string error;
    if (root) {
      try {
        check_output_space(scene, estimate_output_bytes(scene, dt, eng.absorber_memory_size()));
      } catch (const InputError &e) {
        error = e.what();
      }
    }
    broadcast_string(error, 0);
    if (!error.empty())
      throw InputError(error);
  }

  // Runs f on rank 0 alone; what it throws is thrown on every rank, so none
  // is left waiting in the collective that follows (collective). An output
  // that cannot be written stays an OutputError, a refusal an InputError.
  auto on_root = [&](auto &&f) {
    std::string error;
    if (root) {
      try {
        f();
      } catch (const OutputError &e) {
        error = std::string("O") + e.what();
      } catch (const InputError &e) {
        error = std::string("I") + e.what();
      } catch (const std::exception &e) {
        error = std::string("E") + e.what();
      }
    }
    error = first_message(error);
    if (error.empty())
      return;
    if (error[0] == 'O')
      throw OutputError(error.substr(1));
    if (error[0] == 'I')
      throw InputError(error.substr(1));
    throw std::runtime_error(error.substr(1));
  };

  // Rank 0 opens the output; a refusal there (say, a folder it cannot
  // create) reaches every rank.
  std::optional<RunOutput> out;
  std::string partial_path;
  on_root([&] {
    out.emplace(scene.output.folder, scene.output.prefix);
    out->attribute("scene", scene.path);
    out->attribute("representation", to_string(sm.sites.rep));
    out->attribute("dt_s", dt);
    out->attribute("dt_max_s", sm.dt_max);
    out->attribute("spacing_m", a);
    // The accuracy planner's prediction, and its warning (empty: none).
    out->attribute("predicted_misfit", plan.predicted_misfit);
    if (plan.worst >= 0)
      out->attribute("predicted_misfit_receiver", plan.receivers[plan.worst].name);
    out->attribute("accuracy_warn", scene.accuracy.warn);
    out->attribute("accuracy_warning", accuracy_warning);
    out->attribute("ranks", double(nranks));
    partial_path = out->partial_path();
  });
  broadcast_string(partial_path, 0);

  // The whole grid's copy of a field at rank 0 (padded like Lg; on one rank
  // the field itself); collective.
  using HostField = typename Kokkos::View<Scalar *, Kokkos::LayoutRight, Space>::HostMirror;
  // This rank's rows of a field, [L.nx][L.ny][L.nzh] slots, as raw bytes.
  auto box_rows = [&](const HostField &h) {
    std::vector<unsigned char> box;
    box.reserve(std::size_t(L.nx) * L.ny * L.nzh * sizeof(Scalar));
    for (int i = 0; i < L.nx; ++i)
      for (int j = 0; j < L.ny; ++j) {
        const auto *b = reinterpret_cast<const unsigned char *>(&h(L.index(i, j, 0)));
        box.insert(box.end(), b, b + L.nzh * sizeof(Scalar));
      }
    return box;
  };
  auto whole = [&](const typename Engine<Scalar, Space>::Field &f) {
    HostField h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
    if (!sub)
      return h;
    const auto parts = gather_bytes(box_rows(h), 0);
    HostField w("whole", root ? Lg.padded_size() : 0);
    if (root)
      for (int r = 0; r < nranks; ++r) {
        const Box bx = box_of(sub->decomposition, sub->decomposition.coords_of(r));
        std::size_t q = 0;
        for (int i = 0; i < bx.points[0]; ++i)
          for (int j = 0; j < bx.points[1]; ++j, q += Lg.nzh * sizeof(Scalar))
            std::memcpy(&w(Lg.index(bx.origin[0] + i, bx.origin[1] + j, 0)), parts[r].data() + q,
                        Lg.nzh * sizeof(Scalar));
      }
    return w;
  };

  // Snapshots at the nearest step to each requested time.
  std::map<long, std::vector<int>> snap_at;
  for (std::size_t q = 0; q < scene.snapshots.times.size(); ++q)
    snap_at[std::lround(scene.snapshots.times[q] / dt)].push_back(int(q));
  int snap_index = 0;
  // Kept for checkpoints. Written by every rank (parallel HDF5), a volume
  // record holds this rank's box, [L.nx][L.ny][nz]: rank 0 keeps every
  // record, the other ranks their volume parts, in the same order.
  std::vector<SnapshotRecord> taken;
  const bool parallel_out = sub && parallel_hdf5();
  // Rank 0 creates the dataset and closes the file; every rank writes its
  // box; collective.
  auto emit_volume_part = [&](SnapshotRecord r) {
    std::string dataset;
    on_root([&] {
      dataset = out->volume_dataset(r.field, r.index, r.time, r.coord_a, r.coord_b, r.coord_c,
                                    int(sizeof(Scalar)));
      out->suspend();
    });
    broadcast_string(dataset, 0);
    const auto values = in_precision<Scalar>(r.values);
    DatasetPart part;
    part.dataset = dataset;
    part.start = {(unsigned long long)o[0], (unsigned long long)o[1], 0};
    part.stride = {1, 1, 1};
    part.count = {(unsigned long long)L.nx, (unsigned long long)L.ny, (unsigned long long)L.nz};
    part.block = {1, 1, 1};
    part.values = values.data();
    part.bytes = int(sizeof(Scalar));
    write_parts(partial_path, {part});
    if (root)
      out->resume();
    taken.push_back(std::move(r));
  };
  auto emit = [&](SnapshotRecord r) {
    if (r.volume)
      out->snapshot_volume(r.field, r.index, r.time, r.coord_a, r.coord_b, r.coord_c,
                           in_precision<Scalar>(r.values));
    else
      out->snapshot_plane(r.plane, r.through, r.field, r.index, r.time, r.coord_a, r.coord_b,
                          in_precision<Scalar>(r.values));
    taken.push_back(std::move(r));
  };
  // u and v = (u(t) - u(t - dt)) / dt per component, from `get`: the whole
  // grid at rank 0 (whole), or this rank's box with its halo.
  struct SnapFields {
    HostField u[3], v[3];
    const HostField &operator()(const std::string &name) const {
      return name[0] == 'v' ? v[name[1] - 'x'] : u[name[1] - 'x'];
    }
  };
  bool want_v = false;
  for (const auto &f : scene.snapshots.fields)
    want_v = want_v || f[0] == 'v';
  auto snapshot_fields = [&](auto &&get) {
    SnapFields F;
    auto &st = eng.state();
    const typename Engine<Scalar, Space>::Field u[3] = {st.ux, st.uy, st.uz},
                                                pv[3] = {st.px, st.py, st.pz};
    for (int c = 0; c < 3; ++c)
      F.u[c] = get(u[c]);
    if (want_v)
      for (int c = 0; c < 3; ++c) {
        // Always a copy: on host spaces a mirror view would alias the engine's
        // previous level, and the differences below would overwrite it.
        F.v[c] = HostField("v", F.u[c].extent(0));
        Kokkos::deep_copy(F.v[c], get(pv[c]));
        for (std::size_t q = 0; q < F.v[c].extent(0); ++q)
          F.v[c](q) = (F.u[c](q) - F.v[c](q)) / Scalar(dt);
      }
    return F;
  };
  auto coords = [&](int ax) {
    std::vector<double> c(g.points[ax]);
    for (int i = 0; i < g.points[ax]; ++i)
      c[i] = g.origin[ax] + i * a;
    return c;
  };
  // The values at `pts` (cubic points of the whole grid, in order) of a
  // field held box by box (halo filled): each rank computes its own points,
  // rank 0 puts them in order (empty on the other ranks); collective.
  auto gather_points = [&](const HostField &f, const std::vector<std::array<int, 3>> &pts) {
    std::vector<double> mine;
    for (const auto &c : pts)
      if (owns(c))
        mine.push_back(cubic_value(L, f, c[0], c[1], c[2], Lg, o));
    if (!sub)
      return mine;
    const auto *b = reinterpret_cast<const unsigned char *>(mine.data());
    const auto parts =
        gather_bytes(std::vector<unsigned char>(b, b + mine.size() * sizeof(double)), 0);
    std::vector<double> all;
    if (!root)
      return all;
    all.resize(pts.size());
    std::vector<std::size_t> next(std::size_t(nranks), 0);
    for (std::size_t q = 0; q < pts.size(); ++q) {
      const int r = owner_of(sub->decomposition, pts[q]);
      std::memcpy(&all[q], parts[std::size_t(r)].data() + sizeof(double) * next[r]++,
                  sizeof(double));
    }
    return all;
  };
  auto take_snapshot = [&](double t) {
    // This rank's fields; u's halo first, for the points beside the box's
    // faces (the previous level's halo is the last step's).
    if (sub)
      eng.fill_halos();
    const SnapFields F = snapshot_fields([](const typename Engine<Scalar, Space>::Field &f) {
      return HostField(Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f));
    });
    for (const auto &plane : scene.snapshots.planes) {
      const int n0 = plane == "yz" ? 0 : plane == "xz" ? 1 : 2; // normal axis
      const int ax_a = plane == "yz" ? 1 : 0, ax_b = plane == "xy" ? 1 : 2;
      const int c0 = std::clamp(int(std::lround((scene.snapshots.through[n0] - g.origin[n0]) / a)),
                                0, g.points[n0] - 1);
      std::vector<std::array<int, 3>> pts;
      for (int p = 0; p < g.points[ax_a]; ++p)
        for (int q = 0; q < g.points[ax_b]; ++q) {
          std::array<int, 3> c;
          c[n0] = c0;
          c[ax_a] = p;
          c[ax_b] = q;
          pts.push_back(c);
        }
      for (const auto &f : scene.snapshots.fields) {
        std::vector<double> v = gather_points(F(f), pts);
        on_root([&] {
          SnapshotRecord r;
          r.plane = plane;
          r.through = g.origin[n0] + c0 * a;
          r.field = f;
          r.index = snap_index;
          r.time = t;
          r.coord_a = coords(ax_a);
          r.coord_b = coords(ax_b);
          r.values = std::move(v);
          emit(std::move(r));
        });
      }
    }
    if (scene.snapshots.volume) {
      // Every rank its own box (parallel HDF5), or the whole grid at rank 0.
      const bool gathered = sub && !parallel_out;
      std::optional<SnapFields> W;
      if (gathered)
        W = snapshot_fields(whole);
      const FccLayout &V = parallel_out ? L : Lg;
      const std::array<int, 3> vo = parallel_out ? o : std::array<int, 3>{0, 0, 0};
      for (const auto &f : scene.snapshots.fields) {
        // Gathered, only rank 0 has the values (and writes them).
        auto record = [&] {
          const HostField &h = gathered ? (*W)(f) : F(f);
          std::vector<double> v(std::size_t(V.nx) * V.ny * V.nz);
          for (int i = 0; i < V.nx; ++i)
            for (int j = 0; j < V.ny; ++j)
              for (int k = 0; k < V.nz; ++k)
                v[(std::size_t(i) * V.ny + j) * V.nz + k] =
                    cubic_value(V, h, vo[0] + i, vo[1] + j, k, Lg, vo);
          SnapshotRecord r;
          r.volume = true;
          r.field = f;
          r.index = snap_index;
          r.time = t;
          r.coord_a = coords(0);
          r.coord_b = coords(1);
          r.coord_c = coords(2);
          r.values = std::move(v);
          return r;
        };
        if (parallel_out)
          emit_volume_part(record());
        else
          on_root([&] { emit(record()); });
      }
    }
    // On disk now: a full disk shows at this snapshot, not at the end.
    on_root([&] {
      double values = 0;
      for (const auto &plane : scene.snapshots.planes)
        values += double(plane == "yz" ? g.points[1] : g.points[0]) *
                  (plane == "xy" ? g.points[1] : g.points[2]);
      if (scene.snapshots.volume)
        values += double(g.points[0]) * g.points[1] * g.points[2];
      out->flush(fmt::format("snapshot {} (t = {:g} s)", snap_index, t),
                 values * double(scene.snapshots.fields.size()) * sizeof(Scalar));
    });
    ++snap_index;
  };

  BlowUpCheck check;
  check.source_end = source_end;
  check.overflow_u = near_source.over;
  check.expected_u = near_source.total;
  check.precision = sizeof(Scalar) == 4 ? "float" : "double";
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  double last_report = 0;
  const int energy_every = std::max(1, scene.output.energy_every);

  // Checkpoints: the state arrays as raw bytes of Scalar, in a fixed order.
  const std::string key = scene_key(scene, sm, dt, nsteps, int(sizeof(Scalar)));
  const std::string ckpt_path =
      (std::filesystem::path(scene.output.folder) / (scene.output.prefix + ".checkpoint.h5"))
          .string();
  auto fields = [&] {
    auto &st = eng.state();
    return std::array<typename Engine<Scalar, Space>::Field *, 6>{&st.ux, &st.uy, &st.uz,
                                                                  &st.px, &st.py, &st.pz};
  };
  // The whole grid's state, whatever the number of ranks: a checkpoint
  // restarts on any (collective; rank 0 writes it).
  auto write_ckpt = [&](long n) {
    Checkpoint c;
    c.step = n;
    c.scalar_bytes = int(sizeof(Scalar));
    c.dims = {Lg.nx, Lg.ny, Lg.nz};
    c.padded_size = (long long)Lg.padded_size();
    c.snap_index = snap_index;
    c.blowup_reference = check.reference;
    c.scene_key = key;
    c.scene = scene.path;
    const auto f = fields();
    // Written by every rank (parallel HDF5): the state and the volume
    // snapshots are left out here, and each rank writes its box below.
    std::array<std::vector<unsigned char>, 6> rows;
    for (int q = 0; q < 6; ++q) {
      if (parallel_out) {
        rows[q] = box_rows(Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), *f[q]));
        continue;
      }
      const HostField h = whole(*f[q]);
      const auto *b = reinterpret_cast<const unsigned char *>(h.data());
      c.state[q].assign(b, b + h.extent(0) * sizeof(Scalar));
    }
    if (!rw.empty()) {
      auto rec = all_recorded();
      c.rec_rows = (long long)rec.extent(0);
      c.rec_cols = (long long)rec.extent(1);
      const auto *b = reinterpret_cast<const unsigned char *>(rec.data());
      c.recorded.assign(b, b + rec.extent(0) * rec.extent(1) * sizeof(Scalar));
    }
    {
      const std::vector<Scalar> m = eng.absorber_memory(); // collective: rank 0's is the whole
      const auto *b = reinterpret_cast<const unsigned char *>(m.data());
      c.absorber.assign(b, b + m.size() * sizeof(Scalar));
    }
    if (!parallel_out) {
      c.snapshots = taken;
      on_root([&] { write_checkpoint(ckpt_path, c); });
      return;
    }
    // Which records are volumes (their place in rank 0's list): every
    // rank's volume parts are those, in order.
    std::string volumes;
    on_root([&] {
      c.snapshots = taken;
      for (std::size_t q = 0; q < c.snapshots.size(); ++q)
        if (c.snapshots[q].volume) {
          c.snapshots[q].values.clear();
          volumes += std::to_string(q) + " ";
        }
      write_checkpoint(ckpt_path, c); // stays .partial: the ranks write the rest
    });
    broadcast_string(volumes, 0);
    std::vector<DatasetPart> parts;
    const int sb = int(sizeof(Scalar));
    for (int q = 0; q < 6; ++q)
      parts.push_back(rows_part(std::string("/state/") + kCheckpointFields[q], Lg.nyp, Lg.nzh,
                                o[0] + 2, o[1] + 2, L.nx, L.ny, rows[q].data(), sb));
    std::istringstream vq(volumes);
    std::size_t mine = 0;
    for (int q; vq >> q;) {
      while (mine < taken.size() && !taken[mine].volume)
        ++mine;
      parts.push_back(rows_part("/snapshots/" + std::to_string(q) + "/values", Lg.ny, Lg.nz, o[0],
                                o[1], L.nx, L.ny, taken[mine++].values.data(), 8));
    }
    write_parts(ckpt_path + ".partial", parts);
    // Only once every rank's part is in (an all-reduce: no rank leaves it
    // before all have entered) does the checkpoint count.
    max_over_ranks(0);
    on_root([&] { commit_checkpoint(ckpt_path); });
  };
  long n_first = 0;
  if (!restart.empty()) {
    // Rank 0 reads and checks the checkpoint; every rank takes its box.
    Checkpoint c;
    std::string error;
    if (root) {
      try {
        c = read_checkpoint(restart);
        check_checkpoint(c, restart, key, Lg, nsteps, 3 * rw.size(), samples, sizeof(Scalar));
        const std::size_t held = eng.absorber_memory_size() * sizeof(Scalar);
        if (c.absorber.size() != held)
          throw InputError(fmt::format(
              "restart: checkpoint '{}' holds {} values of a PML's memory and this run's layers "
              "({}) hold {}; allowed: a checkpoint of the same scene with the same layers",
              restart, c.absorber.size() / sizeof(Scalar), eng.absorber(), held / sizeof(Scalar)));
      } catch (const InputError &e) {
        error = e.what();
      }
    }
    broadcast_string(error, 0);
    if (!error.empty())
      throw InputError(error);
    const auto f = fields();
    for (int q = 0; q < 6; ++q) {
      broadcast_bytes(c.state[q], 0);
      const auto *whole_state = reinterpret_cast<const Scalar *>(c.state[q].data());
      auto h = Kokkos::create_mirror_view(*f[q]);
      for (int i = -2; i < L.nx + 2; ++i)
        for (int j = -2; j < L.ny + 2; ++j)
          for (int m = 0; m < L.nzh; ++m) {
            const int gi = o[0] + i, gj = o[1] + j;
            h(L.index(i, j, m)) = gi >= -2 && gi < Lg.nx + 2 && gj >= -2 && gj < Lg.ny + 2
                                      ? whole_state[Lg.index(gi, gj, m)]
                                      : Scalar(0);
          }
      Kokkos::deep_copy(*f[q], h);
    }
    if (!rw.empty()) {
      broadcast_bytes(c.recorded, 0);
      auto h = eng.recorded();
      std::size_t row = 0;
      for (std::size_t r = 0; r < rw.size(); ++r)
        if (owner[r] == me)
          std::memcpy(&h(3 * row++, 0), c.recorded.data() + 3 * r * samples * sizeof(Scalar),
                      3 * samples * sizeof(Scalar));
      eng.set_recorded(h);
    }
    if (sub && eng.absorber_memory_size() > 0)
      broadcast_bytes(c.absorber, 0);
    if (!c.absorber.empty()) {
      std::vector<Scalar> m(c.absorber.size() / sizeof(Scalar));
      std::memcpy(m.data(), c.absorber.data(), c.absorber.size());
      eng.set_absorber_memory(m);
    }
    std::vector<double> head{double(c.step), c.blowup_reference, double(c.snap_index)};
    head = {broadcast_double(head[0], 0), broadcast_double(head[1], 0),
            broadcast_double(head[2], 0)};
    c.step = long(head[0]);
    eng.set_step(c.step);
    check.reference = head[1];
    if (!parallel_out) {
      on_root([&] {
        for (auto &r : c.snapshots)
          emit(std::move(r));
      });
    } else {
      // Rank 0 writes the planes again; each volume goes to every rank,
      // which writes its box of it (and keeps that for the next checkpoint).
      const long count = long(broadcast_double(double(c.snapshots.size()), 0));
      for (long q = 0; q < count; ++q) {
        SnapshotRecord r = root ? std::move(c.snapshots[std::size_t(q)]) : SnapshotRecord{};
        if (broadcast_double(r.volume ? 1.0 : 0.0, 0) == 0.0) {
          on_root([&] { emit(std::move(r)); });
          continue;
        }
        std::vector<unsigned char> b;
        if (root) {
          const auto *p = reinterpret_cast<const unsigned char *>(r.values.data());
          b.assign(p, p + r.values.size() * sizeof(double));
        }
        broadcast_bytes(b, 0);
        const auto *all = reinterpret_cast<const double *>(b.data());
        std::vector<double> box(std::size_t(L.nx) * L.ny * L.nz);
        for (int i = 0; i < L.nx; ++i)
          for (int j = 0; j < L.ny; ++j)
            std::memcpy(&box[(std::size_t(i) * L.ny + j) * L.nz],
                        all + (std::size_t(o[0] + i) * Lg.ny + o[1] + j) * Lg.nz,
                        L.nz * sizeof(double));
        r.volume = true;
        r.values = std::move(box);
        emit_volume_part(std::move(r));
      }
    }
    snap_index = int(head[2]);
    n_first = c.step;
    log << fmt::format("restart: from step {} (t = {:.4f} s) of {}\n", c.step, eng.time(), restart);
  }
  const SignalGuard signals;
  const int ckpt_every = scene.output.checkpoint_every;
  const double ckpt_s = 60.0 * scene.output.checkpoint_minutes;
  double last_ckpt = 0;
  for (long n = n_first; n <= nsteps; ++n) {
    const double t = n * dt;
    if (n % every == 0)
      eng.record(int(n / every));
    if (snap_at.count(n))
      take_snapshot(t);
    if (n == nsteps)
      break;
    eng.step(amplitudes(t));
    if ((n + 1) % energy_every == 0 || n + 1 == nsteps) {
      const auto e = eng.energy();
      const std::string stop = check.check(n + 1, eng.time(), e, eng.max_displacement(), a);
      if (!stop.empty()) // the same on every rank: energies and extremes are global
        throw RunStopped(stop + " (output left as " + partial_path + ")");
    }
    const double el = elapsed();
    if (el - last_report > 5.0 || n + 1 == nsteps) {
      last_report = el;
      const double rate = (n + 1 - n_first) / el;
      log << fmt::format("  step {}/{}  t = {:.4f} s  elapsed {}  ETA {}  ({:.2f} M particle "
                         "updates/s)\n",
                         n + 1, nsteps, eng.time(), eta(el), eta((nsteps - n - 1) / rate),
                         rate * Lg.sites() / 1e6);
      log.flush();
    }
    const long done = n + 1;
    int sig = g_signal;
    if (sig == 0 && stop_after_step >= 0 && done >= stop_after_step)
      sig = SIGTERM;
    // Ranks decide together: a signal on any rank, rank 0's clock.
    bool due = ckpt_s > 0 && el - last_ckpt >= ckpt_s;
    if (sub) {
      sig = max_over_ranks(sig);
      if (ckpt_s > 0)
        due = broadcast_double(due ? 1.0 : 0.0, 0) != 0.0;
    }
    if ((ckpt_every > 0 && done % ckpt_every == 0) || due || sig != 0) {
      write_ckpt(done);
      last_ckpt = el;
      log << fmt::format("  checkpoint at step {}: {}\n", done, ckpt_path);
    }
    if (sig != 0) {
      const std::string msg =
          fmt::format("interrupted at step {}: checkpoint written to {}", done, ckpt_path);
      log << msg << "\n";
      log.flush();
      throw Interrupted(msg, sig == SIGINT ? 130 : 143, done, ckpt_path);
    }
  }
  // Receivers: displacement, and velocity by centred differences.
  const auto rec_all = rw.empty() ? decltype(all_recorded())() : all_recorded();
  on_root([&] {
    if (!rw.empty()) {
      const auto &rec = rec_all;
      const int nr = int(rw.size());
      std::vector<double> time(samples), pos;
      for (int q = 0; q < samples; ++q)
        time[q] = q * every * dt;
      std::vector<double> disp(std::size_t(nr) * 3 * samples), vel;
      for (int r = 0; r < nr; ++r)
        for (int c = 0; c < 3; ++c)
          for (int q = 0; q < samples; ++q)
            disp[(std::size_t(r) * 3 + c) * samples + q] = double(rec(3 * r + c, q));
      if (scene.output.velocity && samples > 1) {
        vel.resize(disp.size());
        const double h = every * dt;
        for (std::size_t rc = 0; rc < std::size_t(nr) * 3; ++rc)
          for (int q = 0; q < samples; ++q) {
            const int lo = std::max(0, q - 1), hi = std::min(samples - 1, q + 1);
            // The difference in the run's precision, as the samples are.
            const Scalar du = Scalar(disp[rc * samples + hi]) - Scalar(disp[rc * samples + lo]);
            vel[rc * samples + q] = double(du) / ((hi - lo) * h);
          }
      }
      std::vector<std::string> names;
      for (const auto &r : scene.receivers) {
        names.push_back(r.name);
        pos.insert(pos.end(), r.position.begin(), r.position.end());
      }
      out->receivers(names, pos, time, in_precision<Scalar>(disp), in_precision<Scalar>(vel));
      if (scene.output.segy) {
        // Next to the HDF5 file: PREFIX.sgy (displacement), PREFIX_velocity.sgy.
        ShotGather sg;
        sg.names = names;
        sg.positions = pos;
        if (!scene.sources.empty())
          sg.source = scene.sources[0].position;
        sg.interval_s = every * dt;
        sg.samples = samples;
        const std::filesystem::path base =
            std::filesystem::path(scene.output.folder) / scene.output.prefix;
        sg.traces = std::move(disp);
        sg.units = "displacement, m";
        write_segy_gather(base.string() + ".sgy", sg);
        if (!vel.empty()) {
          sg.traces = std::move(vel);
          sg.units = "velocity, m/s";
          write_segy_gather(base.string() + "_velocity.sgy", sg);
        }
      }
    }
  });
  RunResult res;
  res.steps = nsteps;
  res.wall_s = elapsed();
  on_root([&] { res.output = out->finish(); });
  log << fmt::format("done: {} steps in {:.1f} s; output {}\n", nsteps, res.wall_s, res.output);
  if (sub)
    log << fmt::format("halo exchange: {:.2f} s of rank 0's {:.1f} s ({:.1f} %)\n",
                       eng.halo_exchange_s(), res.wall_s, 100 * eng.halo_exchange_s() / res.wall_s);
  return res;
}

} // namespace

template <class Scalar>
OperatorLimit scene_operator_limit(const Scene &scene, const SceneMedium &sm) {
  EngineOptions opt = scene_engine_options(scene, sm.vp_max, sm.dt_max);
  opt.absorber.pml.on = false;       // the lattice's operator: the layers do not set its limit
  opt.grid.subdomain = sm.subdomain; // then collective
  Engine<Scalar, Kokkos::DefaultExecutionSpace> eng(sm.sites, opt);
  return operator_limit(eng, 60, 1,
                        sm.subdomain ? sm.subdomain->box.origin : std::array<int, 3>{0, 0, 0});
}

// HDF5's own bytes, measured with h5stat on dlm's files and rounded up: the
// superblock, root group and attributes, and per dataset its object header,
// attributes and links (under 1 KiB measured; the XDMF's lines included).
constexpr double kHdf5FileBytes = 16384, kHdf5DatasetBytes = 2048;

OutputEstimate estimate_output_bytes(const Scene &scene, double dt, std::size_t absorber_values) {
  const GridSpec &g = scene.grid;
  const double S = scene.precision == "double" ? 8 : 4;
  const long nsteps = long(std::ceil(scene.time.duration / dt - 1e-9));
  const int every = std::max(1, scene.output.receiver_every);
  const double samples = double(nsteps / every + 1), nr = double(scene.receivers.size());
  const bool velocity = scene.output.velocity && samples > 1;
  OutputEstimate e;
  double datasets = 0;
  if (nr > 0) {
    double names = 0;
    for (const auto &r : scene.receivers)
      names += 16 + 16 + double(r.name.size()); // reference, heap object, text
    e.receivers = names + 24 * nr + 8 * samples + (velocity ? 2 : 1) * 3 * nr * samples * S;
    datasets += velocity ? 5 : 4;
  }
  // One snapshot per distinct step (times rounded to the nearest step).
  std::vector<long> steps;
  for (double t : scene.snapshots.times)
    steps.push_back(std::lround(t / dt));
  std::sort(steps.begin(), steps.end());
  const double times = double(std::unique(steps.begin(), steps.end()) - steps.begin());
  const double fields = double(scene.snapshots.fields.size());
  const double nx = g.points[0], ny = g.points[1], nz = g.points[2];
  double per_time = 0, coords = 0, kept = 0; // kept: a checkpoint's copy, in double
  if (times > 0) {
    for (const auto &plane : scene.snapshots.planes) {
      const double na = plane == "yz" ? ny : nx, nb = plane == "xy" ? ny : nz;
      per_time += fields * na * nb * S;
      coords += (na + nb) * 8;
      kept += times * fields * (na * nb + na + nb) * 8;
      datasets += 2 + times * fields;
    }
    if (scene.snapshots.volume) {
      per_time += fields * nx * ny * nz * S;
      coords += (nx + ny + nz) * 8;
      kept += times * fields * (nx * ny * nz + nx + ny + nz) * 8;
      datasets += 3 + times * fields;
    }
  }
  e.snapshots = times * per_time + coords;
  e.hdf5_overhead = kHdf5FileBytes + datasets * kHdf5DatasetBytes;
  if (scene.output.segy && nr > 0)
    e.segy = (velocity ? 2 : 1) * (3600 + 3 * nr * (240 + 4 * samples));
  if (scene.output.checkpoint_every > 0 || scene.output.checkpoint_minutes > 0) {
    const FccLayout L(g.points[0], g.points[1], g.points[2]);
    const double records =
        times * fields * (double(scene.snapshots.planes.size()) + (scene.snapshots.volume ? 1 : 0));
    e.checkpoint = 6 * double(L.padded_size()) * S + 3 * nr * samples * S +
                   double(absorber_values) * S + kept + kHdf5FileBytes +
                   (10 + 4 * records) * kHdf5DatasetBytes;
  }
  e.reserve = kSpaceReserveBytes;
  return e;
}

void check_output_space(const Scene &scene, const OutputEstimate &need) {
  const std::string &folder = scene.output.folder;
  double free = free_bytes(folder);
  if (free < 0)
    return; // unknown: not refused
  // An earlier run's files that this one replaces in place (truncated).
  namespace fs = std::filesystem;
  for (const char *end : {".h5.partial", ".h5.reserve"}) {
    struct stat st;
    const std::string f = (fs::path(folder) / (scene.output.prefix + end)).string();
    if (::stat(f.c_str(), &st) == 0)
      free += double(st.st_blocks) * 512.0;
  }
  if (need.total() <= free)
    return;
  const std::string base = (fs::path(folder) / scene.output.prefix).string();
  std::string parts = fmt::format("{}.h5 {:.2f} MiB (snapshots {:.2f}, receivers {:.2f}, HDF5's "
                                  "own {:.2f})",
                                  base, need.hdf5() / 1048576.0, need.snapshots / 1048576.0,
                                  need.receivers / 1048576.0, need.hdf5_overhead / 1048576.0);
  if (need.checkpoint > 0)
    parts += fmt::format(", checkpoints 2 x {:.2f} MiB (the next is written before the last "
                         "goes)",
                         need.checkpoint / 1048576.0);
  if (need.segy > 0)
    parts += fmt::format(", SEG-Y {:.2f} MiB", need.segy / 1048576.0);
  parts += fmt::format(", a {:.2f} MiB reserve", need.reserve / 1048576.0);
  throw InputError(fmt::format(
      "output.folder: '{}' has {} free, and this run's outputs need about {}: {}; allowed: "
      "outputs that fit the free space (free some space, choose another output.folder, or ask "
      "for fewer snapshots, fields or receivers, or a larger output.receiver_every)",
      folder, bytes_text(free), bytes_text(need.total()), parts));
}

RunResult run_scene(const Scene &scene, std::ostream &log, const std::string &restart,
                    long stop_after_step) {
  flush_subnormals(); // engine/flush_subnormals.hpp: up to 4x per step otherwise
  // Several ranks: the rank grid is checked first (on every rank alike).
  // Each rank then builds the medium of its own box; the time step is
  // computed by all of them together, the accuracy plan by rank 0 alone,
  // and only rank 0 writes to the log.
  const int nranks = world_size();
  const bool root = world_rank() == 0;
  std::optional<Subdomain> sub;
  if (nranks > 1)
    sub = make_subdomain(plan_decomposition(scene.grid.points, nranks, scene.parallel.ranks),
                         world_rank(), scene.grid.periodic);
  {
    // Each rank's own share (ranks that share a machine share its memory).
    const double need = estimated_bytes(scene, sub ? sub->box.points : scene.grid.points),
                 have = available_memory_bytes();
    std::string error;
    if (need > 0.8 * have)
      error = fmt::format(
          "grid.points: [{}, {}, {}] needs about {:.1f} GiB{}; allowed: at most 80 % of the {:.1f} "
          "GiB of memory available (use a larger grid.spacing, a smaller extent{})",
          scene.grid.points[0], scene.grid.points[1], scene.grid.points[2], need / 1073741824.0,
          sub ? " on each rank" : "", have / 1073741824.0, sub ? " or more ranks" : "");
    if (sub)
      error = first_message(error);
    if (!error.empty())
      throw InputError(error);
  }
  std::ostringstream quiet;
  std::ostream &say = root ? log : quiet;
  if (scene.model && !scene.regions.empty())
    say << "note: [model] is given, so the [[medium]] regions are ignored\n";
  const SceneMedium sm = build_scene_medium(scene, sub);
  say << "media:\n" << sm.summary;
  if (!sm.summary.empty() && sm.summary.back() != '\n')
    say << "\n";
  // Collective with a subdomain; its input errors follow from global values,
  // so every rank throws alike.
  const StabilityLimit limit = scene_dt_limit(scene, sm, say);
  double dt = 0;
  AccuracyPlan plan;
  std::string warning, error;
  if (root) {
    try {
      // Before anything is written: the time step, the accuracy to expect, and its checks.
      const PlanMedia media(scene, limit);
      const TimeStep ts = plan_time_step(media, scene.grid.spacing, scene.accuracy.target);
      dt = ts.dt;
      say << fmt::format("dt = {:.6g} s ({:.3f} of the certified dt_max = {:.6g} s)\n", dt,
                         dt / sm.dt_max, sm.dt_max)
          << describe_time_step(ts) << "\n";
      plan = plan_accuracy(media, scene.grid.spacing, dt);
      warning = check_accuracy(scene, plan, media, say);
    } catch (const InputError &e) {
      if (nranks == 1)
        throw;
      error = e.what();
    }
  }
  if (nranks > 1) {
    broadcast_string(error, 0);
    if (!error.empty())
      throw InputError(error);
    // Planned on rank 0 alone.
    dt = broadcast_double(dt, 0);
  }
  if (scene.precision == "double")
    return run_with<double>(scene, sm, dt, say, restart, stop_after_step, plan, warning);
  return run_with<float>(scene, sm, dt, say, restart, stop_after_step, plan, warning);
}

StabilityLimit scene_dt_limit(const Scene &scene, const SceneMedium &sm, std::ostream &log) {
  // Heterogeneous media: the assembled operator's limit (it can lie below
  // every medium's own); the time step is planned under the smaller.
  StabilityLimit limit{sm.dt_max, false};
  if (sm.sites.rep != Representation::Uniform) {
    const OperatorLimit lim = scene.precision == "double" ? scene_operator_limit<double>(scene, sm)
                                                          : scene_operator_limit<float>(scene, sm);
    log << fmt::format("assembled operator: top eigenvalue {:.6g} 1/s^2 ({} Lanczos iterations), "
                       "limit dt < {:.6g} s with a {:.0f} % margin on the eigenvalue ({:.3f} of "
                       "the certified dt_max)\n",
                       lim.lambda_max, lim.iterations, lim.dt_limit, 100 * (kOperatorMargin - 1),
                       lim.dt_limit / sm.dt_max);
    if (scene.time.dt && *scene.time.dt > lim.dt_limit && *scene.time.dt <= sm.dt_max)
      throw InputError(fmt::format("time.dt: {:.6g} s is above the assembled heterogeneous "
                                   "operator's stability limit; allowed: 0 < dt <= {:.6g} s "
                                   "(Lanczos estimate of its top eigenvalue, {:.0f} % margin)",
                                   *scene.time.dt, lim.dt_limit, 100 * (kOperatorMargin - 1)));
    if (lim.dt_limit < limit.dt)
      limit = {lim.dt_limit, true};
  }
  if (scene.time.dt && *scene.time.dt > sm.dt_max)
    throw InputError(fmt::format("time.dt: {:.6g} s is above the certified stability limit; "
                                 "allowed: 0 < dt <= dt_max = {:.6g} s (fastest qP {:.0f} m/s, a = "
                                 "{} m)",
                                 *scene.time.dt, sm.dt_max, sm.vp_max, scene.grid.spacing));
  return limit;
}

} // namespace dlm
