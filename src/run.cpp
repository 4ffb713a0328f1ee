#include "dlm/run.hpp"

#include "dlm/certificate.hpp"
#include "dlm/output.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>
#include <ostream>

namespace dlm {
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
    if (!ms.generate.empty() || ms.mode == "scale") {
      if (!ms.path.empty())
        throw InputError("model.file: reading HDF5 models is not implemented yet; use "
                         "model.generate = \"thrust_fold\"");
      // The paper's C(x) = vp(x)^2 rho(x) C_base / C33_base: one scalar per particle.
      validate(ms.base, "model.base");
      const Coefficients base = inv.solve(ms.base);
      const Certificate cert = certify(ms.base, inv, base);
      require_stable(cert, "model.base");
      med.rep = Representation::Scaled;
      med.table = {base};
      med.scale.assign(np, 1.0);
      med.mass.assign(np, ms.base.rho * v_eff);
      const std::array<double, 3> ext{g.extent(0), g.extent(1), g.extent(2)};
      double vmax = 0;
      for_padded(L, [&](int i, int j, int k, std::size_t s) {
        const double vp = thrust_fold_vp(i * a, j * a, k * a, ext, ms.vp_range);
        const double rho = gardner_rho(vp);
        med.scale[s] = vp * vp * rho / ms.base.C(2, 2);
        med.mass[s] = rho * v_eff;
        vmax = std::max(vmax, vp);
      });
      // Scaling C by s and m by rho/rho_base scales omega^2 by s rho_base/rho,
      // i.e. by (vp / vp_base)^2: the fastest site bounds the step.
      const double vp_base = std::sqrt(ms.base.C(2, 2) / ms.base.rho);
      out.dt_max = cert.dt_max * vp_base / vmax;
      out.vp_max = cert.vp_max * vmax / vp_base;
      out.distinct = 1;
      out.summary = fmt::format("scaled {} by a thrust-fold model, vp {:.0f}..{:.0f} m/s: {}",
                                ms.base.label, ms.vp_range[0], ms.vp_range[1], cert.verdict);
      return out;
    }
    throw InputError("model.mode: \"" + ms.mode +
                     "\" models from files are not implemented yet; allowed now: "
                     "model.generate = \"thrust_fold\" with mode = \"scale\"");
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

std::string eta(double s) {
  if (!std::isfinite(s))
    return "?";
  const int t = int(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60)
                   : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

template <class Scalar>
RunResult run_with(const Scene &scene, const SceneMedium &sm, double dt, std::ostream &log) {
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
  auto take_snapshot = [&](double t) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().ux);
    auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uy);
    auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), eng.state().uz);
    auto field = [&](const std::string &name) -> const decltype(hx) & {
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
        if (f[0] != 'u')
          continue; // velocity snapshots: not yet
        std::vector<float> v(std::size_t(g.points[ax_a]) * g.points[ax_b]);
        for (int p = 0; p < g.points[ax_a]; ++p)
          for (int q = 0; q < g.points[ax_b]; ++q) {
            int c[3];
            c[n0] = c0;
            c[ax_a] = p;
            c[ax_b] = q;
            v[std::size_t(p) * g.points[ax_b] + q] = cubic_value(L, field(f), c[0], c[1], c[2]);
          }
        out.snapshot_plane(plane, g.origin[n0] + c0 * a, f, snap_index, t, coords(ax_a),
                           coords(ax_b), v);
      }
    }
    if (scene.snapshots.volume)
      for (const auto &f : scene.snapshots.fields) {
        if (f[0] != 'u')
          continue;
        std::vector<float> v(std::size_t(L.nx) * L.ny * L.nz);
        for (int i = 0; i < L.nx; ++i)
          for (int j = 0; j < L.ny; ++j)
            for (int k = 0; k < L.nz; ++k)
              v[(std::size_t(i) * L.ny + j) * L.nz + k] = cubic_value(L, field(f), i, j, k);
        out.snapshot_volume(f, snap_index, t, coords(0), coords(1), coords(2), v);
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
  for (long n = 0; n <= nsteps; ++n) {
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
      const double rate = (n + 1) / el;
      log << fmt::format("  step {}/{}  t = {:.4f} s  elapsed {}  ETA {}  ({:.2f} M particle "
                         "updates/s)\n",
                         n + 1, nsteps, eng.time(), eta(el), eta((nsteps - n - 1) / rate),
                         rate * L.sites() / 1e6);
      log.flush();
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

RunResult run_scene(const Scene &scene, std::ostream &log) {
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
    return run_with<double>(scene, sm, dt, log);
  return run_with<float>(scene, sm, dt, log);
}

} // namespace dlm
