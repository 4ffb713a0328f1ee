#include "dlm/run/run.hpp"

#include "dlm/engine/engine.hpp"
#include "dlm/engine/flush_subnormals.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/io/output.hpp"
#include "dlm/io/parallel_volume.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/parallel/decomposition.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/checkpoint_task.hpp"
#include "dlm/run/energy_check.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/run/on_root.hpp"
#include "dlm/run/operator_limit.hpp"
#include "dlm/run/plan.hpp"
#include "dlm/run/progress.hpp"
#include "dlm/run/rank_box.hpp"
#include "dlm/run/receivers.hpp"
#include "dlm/run/segy_traces.hpp"
#include "dlm/run/snapshots.hpp"
#include "dlm/run/sources.hpp"
#include "dlm/run/stop_signals.hpp"

#include <fmt/format.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <ostream>
#include <sstream>

namespace dlm {

namespace {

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

// The engine's options for this rank's box.
EngineOptions run_engine_options(const Scene &scene, const SceneMedium &sm, double dt) {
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
  return opt;
}

// The log's lines on what the engine runs.
template <class Scalar, class Space>
void log_engine(const Scene &scene, const SceneMedium &sm, double dt, long nsteps,
                const EngineOptions &opt, const Engine<Scalar, Space> &eng, std::ostream &log) {
  const std::optional<Subdomain> &sub = sm.subdomain;
  const FccLayout &L = eng.layout();
  const FccLayout &Lg = sm.grid;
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
                       world_size(), d.dims[0], d.dims[1], d.dims[2], L.nx, L.ny, L.nz, Lg.nx,
                       Lg.ny, Lg.nz,
                       parallel_hdf5() ? "written by every rank (parallel HDF5)"
                                       : "gathered to rank 0 (no parallel HDF5 in this build)");
  }
}

// Outputs that cannot fit the free space: decided on rank 0, refused on
// every rank.
void refuse_outputs_too_large(const Scene &scene, double dt, std::size_t absorber_values,
                              bool root) {
  std::string error;
  if (root) {
    try {
      check_output_space(scene, estimate_output_bytes(scene, dt, absorber_values));
    } catch (const InputError &e) {
      error = e.what();
    }
  }
  broadcast_string(error, 0);
  if (!error.empty())
    throw InputError(error);
}

// Rank 0 opens the output (a refusal there, say a folder it cannot create,
// reaches every rank); returns its .partial path, on every rank.
std::string open_output(std::optional<RunOutput> &out, const Scene &scene, const SceneMedium &sm,
                        double dt, const AccuracyPlan &plan, const std::string &accuracy_warning,
                        bool root) {
  std::string partial_path;
  on_root(root, [&] {
    out.emplace(scene.output.folder, scene.output.prefix);
    out->attribute("scene", scene.path);
    out->attribute("representation", to_string(sm.sites.rep));
    out->attribute("dt_s", dt);
    out->attribute("dt_max_s", sm.dt_max);
    out->attribute("spacing_m", scene.grid.spacing);
    // The accuracy planner's prediction, and its warning (empty: none).
    out->attribute("predicted_misfit", plan.predicted_misfit);
    if (plan.worst >= 0)
      out->attribute("predicted_misfit_receiver", plan.receivers[plan.worst].name);
    out->attribute("accuracy_warn", scene.accuracy.warn);
    out->attribute("accuracy_warning", accuracy_warning);
    out->attribute("ranks", double(world_size()));
    partial_path = out->partial_path();
  });
  broadcast_string(partial_path, 0);
  return partial_path;
}

// The run: its tasks set up in the order their checks and collectives
// come, then the time loop calls each in turn after every step.
template <class Scalar>
RunResult run_with(const Scene &scene, const SceneMedium &sm, double dt, std::ostream &log,
                   const std::string &restart, long stop_after_step, const AccuracyPlan &plan,
                   const std::string &accuracy_warning) {
  using Space = Kokkos::DefaultExecutionSpace;
  // More than one rank: this rank steps its box of the grid (README,
  // "Running on many processes"); rank 0 writes every output.
  const EngineOptions opt = run_engine_options(scene, sm, dt);
  Engine<Scalar, Space> eng(sm.sites, opt);
  const long nsteps = long(std::ceil(scene.time.duration / dt - 1e-9));
  log_engine(scene, sm, dt, nsteps, opt, eng, log);
  const RankBox box(sm.subdomain, eng.layout(), sm.grid, world_rank(), world_size());
  const Sources sources(scene, box);
  for (const auto &forces : sources.mine())
    eng.add_source(forces);
  Receivers<Scalar, Space> receivers(scene, box, nsteps, eng);
  const SegyTraces segy(scene, receivers.size(), receivers.every() * dt, receivers.samples());
  // Amplitudes the arithmetic cannot hold (the same on every rank).
  const SourceDisplacement near_source =
      source_displacement(scene, sm, sources.main_sites(), int(sizeof(Scalar)));
  refuse_overflowing_sources(scene, near_source, int(sizeof(Scalar)));
  refuse_outputs_too_large(scene, dt, eng.absorber_memory_size(), box.root);
  std::optional<RunOutput> out;
  const std::string partial_path =
      open_output(out, scene, sm, dt, plan, accuracy_warning, box.root);

  Snapshots<Scalar, Space> snapshots(scene, box, dt, eng, out, partial_path);
  EnergyCheck energy(scene, sources.end(), near_source, int(sizeof(Scalar)), partial_path);
  Progress progress(nsteps, double(sm.grid.sites()));
  CheckpointTask<Scalar, Space> checkpoint(scene, sm, box, dt, nsteps, eng, receivers, snapshots,
                                           energy);
  const long n_first = restart.empty() ? 0 : checkpoint.restart(restart, log);
  const StopSignals signals(stop_after_step, bool(box.sub));
  for (long n = n_first; n <= nsteps; ++n) {
    const double t = n * dt;
    receivers.record(n);
    if (snapshots.due(n))
      snapshots.take(t);
    if (n == nsteps)
      break;
    eng.step(sources.amplitudes(t));
    const long done = n + 1;
    energy.after_step(done, nsteps, eng);
    const double el = progress.elapsed();
    progress.report(done, n_first, eng.time(), el, log);
    const int sig = signals.pending(done);
    checkpoint.after_step(done, el, sig, log);
    if (sig != 0)
      StopSignals::stop(sig, done, checkpoint.path(), log);
  }
  // Receivers: displacement, and velocity by centred differences.
  const auto rec_all = receivers.empty() ? decltype(receivers.gathered())() : receivers.gathered();
  on_root(box.root, [&] {
    if (receivers.empty())
      return;
    ReceiverTraces tr = receivers.traces(rec_all, dt);
    receivers.write(*out, tr);
    segy.write(tr);
  });
  RunResult res;
  res.steps = nsteps;
  res.wall_s = progress.elapsed();
  on_root(box.root, [&] { res.output = out->finish(); });
  log << fmt::format("done: {} steps in {:.1f} s; output {}\n", nsteps, res.wall_s, res.output);
  if (box.sub)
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
