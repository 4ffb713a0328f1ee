#include "dlm/run.hpp"

#include "dlm/certificate.hpp"
#include "dlm/checkpoint.hpp"
#include "dlm/output.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>

namespace dlm {

static_assert(kDefaultAbsorbingThickness == 30, "keep AbsorbingSpec::thickness in scene.hpp equal");

namespace {

bool inside(const RegionSpec &r, const std::array<double, 3> &x) {
  switch (r.shape) {
  case RegionSpec::Shape::Everywhere:
    return true;
  case RegionSpec::Shape::Box:
    return x[0] >= r.min[0] && x[0] <= r.max[0] && x[1] >= r.min[1] && x[1] <= r.max[1] &&
           x[2] >= r.min[2] && x[2] <= r.max[2];
  case RegionSpec::Shape::Layer:
    return x[2] >= r.z_top && x[2] <= r.z_bottom;
  }
  return false;
}

template <class F> void for_padded(const FccLayout &L, F &&f) {
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m)
        f(i, j, FccLayout::k_of(i, j, m), std::size_t(L.index(i, j, m)));
}

// A model on a regular grid from HDF5: datasets of shape [nx][ny][nz] and
// attributes origin[3], spacing[3] (m) on each dataset or on the file root.
struct GridModel {
  std::array<hsize_t, 3> n{0, 0, 0};
  std::array<double, 3> origin{0, 0, 0}, spacing{1, 1, 1};
  std::map<std::string, std::vector<double>> fields;

  // Trilinear interpolation, clamped to the model's extent.
  double at(const std::string &f, const std::array<double, 3> &x) const {
    const auto &v = fields.at(f);
    hsize_t i0[3];
    double w[3];
    for (int c = 0; c < 3; ++c) {
      double q = (x[c] - origin[c]) / spacing[c];
      q = std::min(std::max(q, 0.0), double(n[c] - 1));
      i0[c] = std::min(hsize_t(q), n[c] > 1 ? n[c] - 2 : 0);
      w[c] = n[c] > 1 ? q - double(i0[c]) : 0.0;
    }
    double sum = 0;
    for (int corner = 0; corner < 8; ++corner) {
      hsize_t id[3];
      double wt = 1;
      for (int c = 0; c < 3; ++c) {
        const int b = (corner >> c) & 1;
        if (b && n[c] == 1) {
          wt = 0;
          break;
        }
        id[c] = i0[c] + b;
        wt *= b ? w[c] : 1 - w[c];
      }
      if (wt != 0)
        sum += wt * v[(id[0] * n[1] + id[1]) * n[2] + id[2]];
    }
    return sum;
  }
};

GridModel read_model(const std::string &path, const std::vector<std::string> &names) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0)
    throw InputError("model.file: '" + path + "' is not an HDF5 file; allowed: HDF5 with datasets " +
                     "vp, rho (and vs) of shape [nx][ny][nz]");
  GridModel gm;
  auto close = [&] { H5Fclose(file); };
  auto read_attr = [&](hid_t obj, const char *name, std::array<double, 3> &out) {
    if (H5Aexists(obj, name) <= 0)
      return false;
    const hid_t at = H5Aopen(obj, name, H5P_DEFAULT);
    const hid_t sp = H5Aget_space(at);
    const hssize_t count = H5Sget_simple_extent_npoints(sp);
    bool ok = count == 3 && H5Aread(at, H5T_NATIVE_DOUBLE, out.data()) >= 0;
    H5Sclose(sp);
    H5Aclose(at);
    if (!ok)
      throw InputError("model.file: '" + path + "' attribute " + name +
                       " must hold 3 numbers (x, y, z)");
    return true;
  };
  read_attr(file, "origin", gm.origin);
  read_attr(file, "spacing", gm.spacing);
  bool first = true;
  for (const auto &name : names) {
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) {
      close();
      throw InputError("model.file: '" + path + "' has no dataset '" + name +
                       "'; required datasets: " + fmt::format("{}", fmt::join(names, ", ")));
    }
    const hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    const hid_t sp = H5Dget_space(ds);
    std::array<hsize_t, 3> dims{0, 0, 0};
    const int rank = H5Sget_simple_extent_ndims(sp);
    if (rank == 3)
      H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
    H5Sclose(sp);
    if (rank != 3 || (!first && dims != gm.n)) {
      H5Dclose(ds);
      close();
      throw InputError(fmt::format("model.file: '{}' dataset '{}' has rank {} shape [{}]; allowed: "
                                   "rank 3, [nx][ny][nz]{}",
                                   path, name, rank, fmt::join(dims, ", "),
                                   first ? "" : fmt::format(" = [{}] like the first dataset",
                                                            fmt::join(gm.n, ", "))));
    }
    gm.n = dims;
    first = false;
    read_attr(ds, "origin", gm.origin);
    read_attr(ds, "spacing", gm.spacing);
    std::vector<double> v(dims[0] * dims[1] * dims[2]);
    const herr_t rc = H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(ds);
    if (rc < 0) {
      close();
      throw InputError("model.file: '" + path + "' dataset '" + name + "' is not numeric");
    }
    for (std::size_t q = 0; q < v.size(); ++q)
      if (!std::isfinite(v[q]) || v[q] <= 0) {
        close();
        const hsize_t k = q % dims[2], j = (q / dims[2]) % dims[1], i = q / (dims[1] * dims[2]);
        throw InputError(fmt::format("model.file: '{}' dataset '{}' [{}][{}][{}] = {}; allowed: "
                                     "finite and > 0",
                                     path, name, i, j, k, v[q]));
      }
    gm.fields[name] = std::move(v);
  }
  close();
  for (int c = 0; c < 3; ++c)
    if (!(gm.spacing[c] > 0))
      throw InputError(fmt::format("model.file: '{}' spacing[{}] = {}; allowed: > 0", path, c,
                                   gm.spacing[c]));
  return gm;
}

} // namespace

double thrust_fold_vp(double x, double y, double z, const std::array<double, 3> &L,
                      const std::array<double, 2> &vp_range) {
  // Six layers whose tops are folded (anticline along y) and offset by a
  // thrust fault dipping from the surface at 40% of x to depth.
  const double fold = 0.10 * L[2] * std::sin(M_PI * x / L[0]) * std::cos(0.5 * M_PI * (y / L[1] - 0.5));
  const double fault_x = 0.40 * L[0] + 0.6 * z;
  const double uplift = x > fault_x ? 0.15 * L[2] : 0.0;
  const double depth = std::min(std::max(z + fold + uplift, 0.0), L[2]);
  const int layer = std::min(5, int(6.0 * depth / L[2]));
  return vp_range[0] + (vp_range[1] - vp_range[0]) * layer / 5.0;
}

SceneMedium build_scene_medium(const Scene &scene) {
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  SceneMedium out;
  SiteMedium &med = out.sites;
  med.spacing = a;
  med.layout = FccLayout(g.points[0], g.points[1], g.points[2]);
  const FccLayout &L = med.layout;
  const std::size_t np = L.padded_size();
  const StiffnessInversion inv(a);
  const double v_eff = inv.springs().volume_per_particle();
  std::string summary;
  auto pos = [&](int i, int j, int k) {
    return std::array<double, 3>{g.origin[0] + i * a, g.origin[1] + j * a, g.origin[2] + k * a};
  };

  if (scene.model) {
    const ModelSpec &ms = *scene.model;
    const std::array<double, 3> ext{g.extent(0), g.extent(1), g.extent(2)};
    GridModel gm;
    if (ms.generate.empty())
      gm = read_model(ms.path, ms.mode == "scale" ? std::vector<std::string>{"vp", "rho"}
                                                  : std::vector<std::string>{"vp", "vs", "rho"});
    // vp, vs, rho at a site, from the file or the generated model.
    auto sample = [&](int i, int j, int k) {
      const auto x = pos(i, j, k);
      if (!ms.generate.empty()) {
        const double vp = thrust_fold_vp(i * a, j * a, k * a, ext, ms.vp_range);
        return std::array<double, 3>{vp, vp / std::sqrt(3.0), gardner_rho(vp)};
      }
      return std::array<double, 3>{gm.at("vp", x), ms.mode == "scale" ? 0.0 : gm.at("vs", x),
                                   gm.at("rho", x)};
    };
    double vmax = 0, vmin = INFINITY;
    if (ms.mode == "scale") {
      // The paper's C(x) = vp(x)^2 rho(x) C_base / C33_base: one scalar per particle.
      validate(ms.base, "model.base");
      const Coefficients base = inv.solve(ms.base);
      const Certificate cert = certify(ms.base, inv, base);
      require_stable(cert, "model.base");
      med.rep = Representation::Scaled;
      med.table = {base};
      med.scale.assign(np, 1.0);
      med.mass.assign(np, ms.base.rho * v_eff);
      for_padded(L, [&](int i, int j, int k, std::size_t s) {
        const auto v = sample(i, j, k);
        med.scale[s] = v[0] * v[0] * v[2] / ms.base.C(2, 2);
        med.mass[s] = v[2] * v_eff;
        vmax = std::max(vmax, v[0]);
        vmin = std::min(vmin, v[0]);
      });
      // Scaling C by s and m by rho/rho_base scales omega^2 by (vp / vp_base)^2:
      // the fastest site bounds the step.
      const double vp_base = std::sqrt(ms.base.C(2, 2) / ms.base.rho);
      out.dt_max = cert.dt_max * vp_base / vmax;
      out.vp_max = cert.vp_max * vmax / vp_base;
      out.distinct = 1;
      out.summary = fmt::format("scaled {} by {}, vp {:.0f}..{:.0f} m/s: {}", ms.base.label,
                                ms.generate.empty() ? "model " + ms.path : "a thrust-fold model",
                                vmin, vmax, cert.verdict);
      return out;
    }
    // Isotropic per site: 21 coefficients per particle (the inversion is
    // linear, so each site costs one back-substitution). Isotropic media are
    // lattice-stable for every Poisson ratio, with vp dt_max / a = 1.069.
    med.rep = Representation::Full;
    med.full.assign(np, Coefficients{});
    med.mass.assign(np, 1.0);
    double courant = 0;
    for_padded(L, [&](int i, int j, int k, std::size_t s) {
      const auto v = sample(i, j, k);
      const auto x = pos(i, j, k);
      Medium m;
      try {
        m = isotropic(v[0], v[1], v[2]);
      } catch (const InputError &e) {
        throw InputError(fmt::format("model.file: at x = ({}, {}, {}) m: {}", x[0], x[1], x[2],
                                     e.what()));
      }
      med.full[s] = inv.solve(m);
      med.mass[s] = v[2] * v_eff;
      vmax = std::max(vmax, v[0]);
      vmin = std::min(vmin, v[0]);
      if (courant == 0)
        courant = certify(m, inv, med.full[s]).courant;
    });
    out.dt_max = courant * a / vmax;
    out.vp_max = vmax;
    out.distinct = 1;
    out.summary = fmt::format("isotropic model {}, vp {:.0f}..{:.0f} m/s, Courant limit {:.4f}",
                              ms.path, vmin, vmax, courant);
    return out;
  }

  // Regions: the last region containing a site wins; distinct media are
  // inverted and certified once each.
  std::vector<int> region_of(np, 0);
  std::vector<int> used(scene.regions.size(), 0);
  for_padded(L, [&](int i, int j, int k, std::size_t s) {
    int r = 0;
    for (std::size_t q = 0; q < scene.regions.size(); ++q)
      if (inside(scene.regions[q], pos(i, j, k)))
        r = int(q);
    region_of[s] = r;
    used[r] = 1;
  });
  std::vector<int> table_of(scene.regions.size(), -1);
  out.dt_max = INFINITY;
  for (std::size_t q = 0; q < scene.regions.size(); ++q) {
    if (!used[q])
      continue;
    const Medium &m = scene.regions[q].medium;
    const std::string field = "medium[" + std::to_string(q) + "]";
    validate(m, field);
    const Coefficients c = inv.solve(m);
    const Certificate cert = certify(m, inv, c);
    require_stable(cert, field);
    table_of[q] = int(med.table.size());
    med.table.push_back(c);
    med.table_mass.push_back(m.rho * v_eff);
    out.dt_max = std::min(out.dt_max, cert.dt_max);
    out.vp_max = std::max(out.vp_max, cert.vp_max);
    summary += fmt::format("  {}: {}\n", scene.regions[q].name.empty() ? field : scene.regions[q].name,
                           cert.verdict);
  }
  if (med.table.size() > 255)
    throw InputError("medium: " + std::to_string(med.table.size()) +
                     " distinct media; allowed: at most 255");
  out.distinct = int(med.table.size());
  out.summary = summary;
  if (med.table.size() == 1 && scene.representation != "full") {
    med.rep = Representation::Uniform;
  } else {
    med.rep = Representation::Indexed;
    med.index.assign(np, 0);
    for_padded(L, [&](int, int, int, std::size_t s) {
      med.index[s] = std::uint8_t(table_of[region_of[s]]);
    });
  }
  if (scene.representation == "full") {
    SiteMedium f = med;
    f.rep = Representation::Full;
    f.full.assign(np, med.table[0]);
    f.mass.assign(np, med.table_mass[0]);
    for_padded(L, [&](int, int, int, std::size_t s) {
      f.full[s] = med.coefficients_at(s);
      f.mass[s] = med.mass_at(s);
    });
    f.index.clear();
    out.sites = f;
  }
  return out;
}

namespace {

// Cubic-grid value at (i, j, k): the site itself, or for a point of odd
// parity the mean of its (up to 6) face neighbours, which are sites.
template <class H> float cubic_value(const FccLayout &L, const H &u, int i, int j, int k) {
  if (((i + j + k) & 1) == 0)
    return float(u(L.index(i, j, FccLayout::m_of(k))));
  double sum = 0;
  int n = 0;
  const int c[3] = {i, j, k}, np[3] = {L.nx, L.ny, L.nz};
  for (int ax = 0; ax < 3; ++ax)
    for (int s : {-1, 1}) {
      int q[3] = {c[0], c[1], c[2]};
      q[ax] += s;
      if (q[ax] < 0 || q[ax] >= np[ax])
        continue;
      sum += u(L.index(q[0], q[1], FccLayout::m_of(q[2])));
      ++n;
    }
  return float(sum / n);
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

std::string eta(double s) {
  if (!std::isfinite(s))
    return "?";
  const int t = int(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60)
                   : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

template <class Scalar>
RunResult run_with(const Scene &scene, const SceneMedium &sm, double dt, std::ostream &log,
                   const std::string &restart, long stop_after_step) {
  using Space = Kokkos::DefaultExecutionSpace;
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  EngineOptions opt;
  opt.dt = dt;
  opt.periodic = g.periodic;
  opt.free_surface = scene.free_surface;
  for (int f = 0; f < 6; ++f)
    opt.absorbing[f] = scene.absorbing.faces[f] ? scene.absorbing.thickness : 0;
  const double strength =
      scene.absorbing.strength > 0 ? scene.absorbing.strength : kDefaultAbsorbingStrength;
  if (scene.absorbing.thickness > 0)
    opt.absorbing_eta_max = absorbing_eta_max(strength, scene.absorbing.thickness, sm.vp_max, a);
  Engine<Scalar, Space> eng(sm.sites, opt);
  const long nsteps = long(std::ceil(scene.time.duration / dt - 1e-9));
  const FccLayout &L = eng.layout();
  log << fmt::format("representation: {} ({} kernel), {:.1f} bytes per particle, {} particles, "
                     "{} steps of {:.4g} s on {} ({})\n",
                     to_string(sm.sites.rep), eng.uses_stencil() ? "stencil" : "spring-gather",
                     sm.sites.bytes_per_particle(sizeof(Scalar)), L.sites(), nsteps, dt,
                     Space::name(), sizeof(Scalar) == 4 ? "float" : "double");

  // Sources.
  double source_end = 0;
  for (const auto &src : scene.sources) {
    std::vector<SiteForce> forces;
    if (src.kind == SourceSpec::Kind::PointForce) {
      for (const auto &sw : spread_weights(src.position, a, g.points, g.origin))
        forces.push_back({sw.site,
                          {src.amplitude * src.direction[0] * sw.w,
                           src.amplitude * src.direction[1] * sw.w,
                           src.amplitude * src.direction[2] * sw.w}});
    } else {
      std::array<double, 6> M = src.moment;
      for (auto &x : M)
        x *= src.amplitude;
      forces = moment_forces(src.position, M, a, g.points, g.origin);
    }
    eng.add_source(forces);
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
  if (!rw.empty())
    eng.set_receivers(rw, samples);

  RunOutput out(scene.output.folder, scene.output.prefix);
  out.attribute("scene", scene.path);
  out.attribute("representation", to_string(sm.sites.rep));
  out.attribute("dt_s", dt);
  out.attribute("dt_max_s", sm.dt_max);
  out.attribute("spacing_m", a);

  // Snapshots at the nearest step to each requested time.
  std::map<long, std::vector<int>> snap_at;
  for (std::size_t q = 0; q < scene.snapshots.times.size(); ++q)
    snap_at[std::lround(scene.snapshots.times[q] / dt)].push_back(int(q));
  int snap_index = 0;
  std::vector<SnapshotRecord> taken; // kept for checkpoints
  auto emit = [&](SnapshotRecord r) {
    if (r.volume)
      out.snapshot_volume(r.field, r.index, r.time, r.coord_a, r.coord_b, r.coord_c, r.values);
    else
      out.snapshot_plane(r.plane, r.through, r.field, r.index, r.time, r.coord_a, r.coord_b,
                         r.values);
    taken.push_back(std::move(r));
  };
  auto take_snapshot = [&](double t) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().ux);
    auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uy);
    auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uz);
    // Velocity by the backward difference (u(t) - u(t - dt)) / dt.
    decltype(hx) vx, vy, vz;
    bool want_v = false;
    for (const auto &f : scene.snapshots.fields)
      want_v = want_v || f[0] == 'v';
    if (want_v) {
      // Always a copy: on host spaces a mirror view would alias the engine's
      // previous level, and the differences below would overwrite it.
      vx = decltype(hx)("vx", hx.extent(0));
      vy = decltype(hx)("vy", hx.extent(0));
      vz = decltype(hx)("vz", hx.extent(0));
      Kokkos::deep_copy(vx, eng.state().px);
      Kokkos::deep_copy(vy, eng.state().py);
      Kokkos::deep_copy(vz, eng.state().pz);
      for (std::size_t q = 0; q < vx.extent(0); ++q) {
        vx(q) = (hx(q) - vx(q)) / Scalar(dt);
        vy(q) = (hy(q) - vy(q)) / Scalar(dt);
        vz(q) = (hz(q) - vz(q)) / Scalar(dt);
      }
    }
    auto field = [&](const std::string &name) -> const decltype(hx) & {
      if (name[0] == 'v')
        return name == "vx" ? vx : name == "vy" ? vy : vz;
      return name == "ux" ? hx : name == "uy" ? hy : hz;
    };
    auto coords = [&](int ax) {
      std::vector<double> c(g.points[ax]);
      for (int i = 0; i < g.points[ax]; ++i)
        c[i] = g.origin[ax] + i * a;
      return c;
    };
    for (const auto &plane : scene.snapshots.planes) {
      const int n0 = plane == "yz" ? 0 : plane == "xz" ? 1 : 2; // normal axis
      const int ax_a = plane == "yz" ? 1 : 0, ax_b = plane == "xy" ? 1 : 2;
      const int c0 = std::clamp(int(std::lround((scene.snapshots.through[n0] - g.origin[n0]) / a)),
                                0, g.points[n0] - 1);
      for (const auto &f : scene.snapshots.fields) {
        std::vector<float> v(std::size_t(g.points[ax_a]) * g.points[ax_b]);
        for (int p = 0; p < g.points[ax_a]; ++p)
          for (int q = 0; q < g.points[ax_b]; ++q) {
            int c[3];
            c[n0] = c0;
            c[ax_a] = p;
            c[ax_b] = q;
            v[std::size_t(p) * g.points[ax_b] + q] = cubic_value(L, field(f), c[0], c[1], c[2]);
          }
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
      }
    }
    if (scene.snapshots.volume)
      for (const auto &f : scene.snapshots.fields) {
        std::vector<float> v(std::size_t(L.nx) * L.ny * L.nz);
        for (int i = 0; i < L.nx; ++i)
          for (int j = 0; j < L.ny; ++j)
            for (int k = 0; k < L.nz; ++k)
              v[(std::size_t(i) * L.ny + j) * L.nz + k] = cubic_value(L, field(f), i, j, k);
        SnapshotRecord r;
        r.volume = true;
        r.field = f;
        r.index = snap_index;
        r.time = t;
        r.coord_a = coords(0);
        r.coord_b = coords(1);
        r.coord_c = coords(2);
        r.values = std::move(v);
        emit(std::move(r));
      }
    ++snap_index;
  };

  BlowUpCheck check;
  check.source_end = source_end;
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
  auto write_ckpt = [&](long n) {
    Checkpoint c;
    c.step = n;
    c.scalar_bytes = int(sizeof(Scalar));
    c.dims = {L.nx, L.ny, L.nz};
    c.padded_size = (long long)L.padded_size();
    c.snap_index = snap_index;
    c.blowup_reference = check.reference;
    c.scene_key = key;
    c.scene = scene.path;
    const auto f = fields();
    for (int q = 0; q < 6; ++q) {
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), *f[q]);
      const auto *b = reinterpret_cast<const unsigned char *>(h.data());
      c.state[q].assign(b, b + h.extent(0) * sizeof(Scalar));
    }
    if (!rw.empty()) {
      auto rec = eng.recorded();
      c.rec_rows = (long long)rec.extent(0);
      c.rec_cols = (long long)rec.extent(1);
      const auto *b = reinterpret_cast<const unsigned char *>(rec.data());
      c.recorded.assign(b, b + rec.extent(0) * rec.extent(1) * sizeof(Scalar));
    }
    c.snapshots = taken;
    write_checkpoint(ckpt_path, c);
  };
  long n_first = 0;
  if (!restart.empty()) {
    Checkpoint c = read_checkpoint(restart);
    const std::string where = "restart: checkpoint '" + restart + "'";
    if (c.scalar_bytes != int(sizeof(Scalar)))
      throw InputError(fmt::format("{} holds {}-byte scalars; allowed: a checkpoint of this scene "
                                   "at precision = \"{}\" ({}-byte scalars)",
                                   where, c.scalar_bytes, sizeof(Scalar) == 4 ? "float" : "double",
                                   sizeof(Scalar)));
    if (c.dims != std::array<long long, 3>{L.nx, L.ny, L.nz} ||
        c.padded_size != (long long)L.padded_size())
      throw InputError(fmt::format("{} has grid points [{}]; allowed: a checkpoint of this scene "
                                   "(grid points [{}, {}, {}])",
                                   where, fmt::join(c.dims, ", "), L.nx, L.ny, L.nz));
    if (c.scene_key != key)
      throw InputError(where + " was written for a different scene (" + c.scene + ": " +
                       key_difference(c.scene_key, key) +
                       "); allowed: a checkpoint of the same scene (only output.folder, "
                       "output.prefix and the checkpoint keys may change)");
    if (c.step < 0 || c.step > nsteps)
      throw InputError(
          fmt::format("{} is at step {}; allowed: 0 .. {} steps", where, c.step, nsteps));
    const std::size_t nr3 = 3 * rw.size();
    if (std::size_t(c.rec_rows) != nr3 || (nr3 > 0 && c.rec_cols != samples))
      throw InputError(fmt::format("{} holds receiver samples [{}][{}]; allowed: [{}][{}]", where,
                                   c.rec_rows, c.rec_cols, nr3, samples));
    const auto f = fields();
    for (int q = 0; q < 6; ++q) {
      auto h = Kokkos::create_mirror_view(*f[q]);
      std::memcpy(h.data(), c.state[q].data(), c.state[q].size());
      Kokkos::deep_copy(*f[q], h);
    }
    if (nr3 > 0) {
      auto h = eng.recorded();
      std::memcpy(h.data(), c.recorded.data(), c.recorded.size());
      eng.set_recorded(h);
    }
    eng.set_step(c.step);
    check.reference = c.blowup_reference;
    for (auto &r : c.snapshots)
      emit(std::move(r));
    snap_index = c.snap_index;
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
      if (!stop.empty())
        throw std::runtime_error(stop + " (output left as " + out.partial_path() + ")");
    }
    const double el = elapsed();
    if (el - last_report > 5.0 || n + 1 == nsteps) {
      last_report = el;
      const double rate = (n + 1 - n_first) / el;
      log << fmt::format("  step {}/{}  t = {:.4f} s  elapsed {}  ETA {}  ({:.2f} M particle "
                         "updates/s)\n",
                         n + 1, nsteps, eng.time(), eta(el), eta((nsteps - n - 1) / rate),
                         rate * L.sites() / 1e6);
      log.flush();
    }
    const long done = n + 1;
    int sig = g_signal;
    if (sig == 0 && stop_after_step >= 0 && done >= stop_after_step)
      sig = SIGTERM;
    if ((ckpt_every > 0 && done % ckpt_every == 0) || (ckpt_s > 0 && el - last_ckpt >= ckpt_s) ||
        sig != 0) {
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
  if (!rw.empty()) {
    auto rec = eng.recorded();
    const int nr = int(rw.size());
    std::vector<double> time(samples), pos;
    for (int q = 0; q < samples; ++q)
      time[q] = q * every * dt;
    std::vector<float> disp(std::size_t(nr) * 3 * samples), vel;
    for (int r = 0; r < nr; ++r)
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < samples; ++q)
          disp[(std::size_t(r) * 3 + c) * samples + q] = float(rec(3 * r + c, q));
    if (scene.output.velocity && samples > 1) {
      vel.resize(disp.size());
      const double h = every * dt;
      for (std::size_t rc = 0; rc < std::size_t(nr) * 3; ++rc)
        for (int q = 0; q < samples; ++q) {
          const int lo = std::max(0, q - 1), hi = std::min(samples - 1, q + 1);
          vel[rc * samples + q] =
              float((disp[rc * samples + hi] - disp[rc * samples + lo]) / ((hi - lo) * h));
        }
    }
    std::vector<std::string> names;
    for (const auto &r : scene.receivers) {
      names.push_back(r.name);
      pos.insert(pos.end(), r.position.begin(), r.position.end());
    }
    out.receivers(names, pos, time, disp, vel);
  }
  RunResult res;
  res.steps = nsteps;
  res.wall_s = elapsed();
  res.output = out.finish();
  log << fmt::format("done: {} steps in {:.1f} s; output {}\n", nsteps, res.wall_s, res.output);
  return res;
}

} // namespace

double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  while (in >> key >> kb) {
    if (key == "MemAvailable:")
      return kb * 1024.0;
    in.ignore(256, '\n');
  }
  return INFINITY; // unknown: do not refuse
}

double estimated_bytes(const Scene &scene) {
  const FccLayout L(scene.grid.points[0], scene.grid.points[1], scene.grid.points[2]);
  const double np = double(L.padded_size());
  const int scalar = scene.precision == "double" ? 8 : 4;
  // Device: two time levels + energy scratch (3 + 3 + 3 scalars) and the medium;
  // host: the medium in double while it is built (worst case: 21 + 1 per site).
  double per = 9.0 * scalar + 8.0;
  if (scene.model && scene.model->mode == "isotropic")
    per += 22.0 * scalar + 8.0 * 23;
  else if (scene.model || scene.representation == "full")
    per += 22.0 * scalar + 8.0 * 23;
  else
    per += 1.0 + 8.0;
  return per * np;
}

RunResult run_scene(const Scene &scene, std::ostream &log, const std::string &restart,
                    long stop_after_step) {
  {
    const double need = estimated_bytes(scene), have = available_memory_bytes();
    if (need > 0.8 * have)
      throw InputError(fmt::format(
          "grid.points: [{}, {}, {}] needs about {:.1f} GiB; allowed: at most 80 % of the {:.1f} GiB "
          "of memory available (use a larger grid.spacing or a smaller extent)",
          scene.grid.points[0], scene.grid.points[1], scene.grid.points[2], need / 1073741824.0,
          have / 1073741824.0));
  }
  if (scene.model && !scene.regions.empty())
    log << "note: [model] is given, so the [[medium]] regions are ignored\n";
  const SceneMedium sm = build_scene_medium(scene);
  log << "media:\n" << sm.summary;
  if (!sm.summary.empty() && sm.summary.back() != '\n')
    log << "\n";
  double dt = scene.time.dt ? *scene.time.dt : scene.time.dt_fraction * sm.dt_max;
  if (scene.time.dt && *scene.time.dt > sm.dt_max)
    throw InputError(fmt::format("time.dt: {:.6g} s is above the certified stability limit; "
                                 "allowed: 0 < dt <= dt_max = {:.6g} s (fastest qP {:.0f} m/s, a = "
                                 "{} m)",
                                 *scene.time.dt, sm.dt_max, sm.vp_max, scene.grid.spacing));
  log << fmt::format("dt = {:.6g} s ({:.3f} of the certified dt_max = {:.6g} s)\n", dt,
                     dt / sm.dt_max, sm.dt_max);
  if (scene.precision == "double")
    return run_with<double>(scene, sm, dt, log, restart, stop_after_step);
  return run_with<float>(scene, sm, dt, log, restart, stop_after_step);
}

} // namespace dlm
