#include "dlm/lattice/fcc_layout.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/run/plan.hpp"
#include "dlm/run/run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ostream>
#include <sstream>

#include <unistd.h>

namespace dlm {

namespace {

// Points per axis for the scene's extent at spacing a (grid.extent's rule: even, covering).
std::array<int, 3> points_at(const GridSpec &g, double a) {
  std::array<int, 3> p;
  for (int ax = 0; ax < 3; ++ax) {
    const int n = int(std::ceil(g.extent(ax) / a * (1 - 1e-12))) + 1;
    p[ax] = std::max(2, n + (n % 2));
  }
  return p;
}

std::string json_string(const std::string &s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20)
      o += fmt::format("\\u{:04x}", int(c));
    else
      o += c;
  }
  return o + "\"";
}

// JSON has no NaN or infinity: null.
std::string jnum(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "null"; }

std::string percent(double e) {
  return std::isfinite(e) ? fmt::format("{:+.2f} %", 100 * e) : "none (not carried)";
}

template <class Scalar> double time_kernel(const Scene &small) {
  using Space = Kokkos::DefaultExecutionSpace;
  const SceneMedium sm = build_scene_medium(small);
  // The rate hardly depends on dt (it only sets the layers' coefficients).
  const double dt = small.time.dt_fraction.value_or(kDtMargin) * sm.dt_max;
  Engine<Scalar, Space> eng(sm.sites, scene_engine_options(small, sm.vp_max, dt));
  for (int s = 0; s < 3; ++s)
    eng.step();
  Kokkos::fence();
  const auto start = std::chrono::steady_clock::now();
  long steps = 0;
  double el = 0;
  while (el < 0.3 || steps < 5) {
    eng.step();
    ++steps;
    Kokkos::fence();
    el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return double(eng.layout().sites()) * steps / el;
}

} // namespace

double measure_update_rate(const Scene &scene) {
  Scene small = scene;
  for (int ax = 0; ax < 3; ++ax)
    small.grid.points[ax] = std::min(scene.grid.points[ax], 64);
  small.absorbing.thickness = std::min(scene.absorbing.thickness, 8);
  small.receivers.clear();
  small.sources.clear();
  return scene.precision == "double" ? time_kernel<double>(small) : time_kernel<float>(small);
}

TradeoffRow tradeoff_row(const PlanMedia &media, double a, double rate) {
  TradeoffRow r;
  r.spacing = a;
  const TimeStep ts = plan_time_step(media, a, media.scene().accuracy.target);
  r.dt = ts.dt;
  r.predicted_misfit = ts.predicted_misfit;
  Scene s = media.scene();
  s.grid.points = points_at(s.grid, a);
  s.grid.spacing = a;
  const FccLayout L(s.grid.points[0], s.grid.points[1], s.grid.points[2]);
  r.particles = double(L.sites());
  r.steps = std::ceil(s.time.duration / r.dt - 1e-9);
  r.memory_bytes = estimated_bytes(s);
  r.wall_s = rate > 0 ? r.particles * r.steps / rate : NAN;
  return r;
}

Scene load_planned_scene(const std::string &path, const std::vector<std::string> &overrides,
                         double *chosen) {
  Scene scene = load_scene(path, overrides);
  if (chosen)
    *chosen = 0;
  if (!scene.grid.spacing_auto)
    return scene;
  const PlanMedia media(scene);
  const double a = recommended_spacing(media, scene.accuracy.target);
  std::vector<std::string> with = overrides;
  with.push_back(fmt::format("grid.spacing={:.17g}", a));
  if (chosen)
    *chosen = a;
  try {
    return load_scene(path, with);
  } catch (const InputError &e) {
    throw InputError(fmt::format("{} (with grid.spacing = \"auto\" chosen as {:.4g} m for "
                                 "accuracy.target = {})",
                                 e.what(), a, scene.accuracy.target));
  }
}

namespace {

constexpr const char *kFaceNames[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};

// ": the largest off face x+ (qS1 at 12 degrees, 80 % of it)", or "".
std::string echo_source(const ReceiverAccuracy &r) {
  if (r.echo_face < 0 || !(r.echo_misfit > 0))
    return "";
  return fmt::format(" (the largest: {} off face {}{} at {:.0f} degrees, {:.0f} % of the echo "
                     "energy)",
                     wave_name(r.echo_sheet), kFaceNames[r.echo_face],
                     r.echo_via_surface ? " by the free surface" : "", r.echo_angle_deg,
                     100 * r.echo_share);
}

} // namespace

std::string format_plan(const AccuracyPlan &p) {
  std::string o = fmt::format("accuracy plan (a = {:.4g} m, dt = {:.4g} s):\n", p.spacing, p.dt);
  for (const auto &m : p.media)
    o += fmt::format("  {}: slowest {} {:.1f} m/s along ({:.3f}, {:.3f}, {:.3f}); {:.2f} points "
                     "per wavelength at the highest source frequency: lattice phase error {}, "
                     "group error {}\n",
                     m.name, wave_name(m.slowest.sheet), m.slowest.velocity, m.slowest.direction[0],
                     m.slowest.direction[1], m.slowest.direction[2], m.ppw, percent(m.phase_error),
                     percent(m.group_error));
  for (std::size_t s = 0; s < p.sources.size(); ++s) {
    const auto &src = p.sources[s];
    o += fmt::format("  source[{}]: {} wavelet, peak {:.4g} Hz, highest significant frequency "
                     "{:.4g} Hz (amplitude spectrum at {:g} % of its peak): {} ({:.3g} samples "
                     "per period); Verlet phase error there {}\n",
                     s, src.band.wavelet, src.band.f_peak, src.band.f_max, 100 * src.band.fraction,
                     src.dt_samples ? "dt samples it" : "dt does NOT sample it",
                     src.samples_per_period, percent(src.time_step_error));
  }
  if (p.worst >= 0) {
    const ReceiverAccuracy &r = p.receivers[p.worst];
    double farthest = 0;
    int far = 0;
    for (std::size_t i = 0; i < p.receivers.size(); ++i)
      if (p.receivers[i].distance_m > farthest)
        farthest = p.receivers[i].distance_m, far = int(i);
    const ReceiverAccuracy &f = p.receivers[far];
    o += fmt::format("  {} receiver{}; farthest {} at {:.1f} m from source[{}]: {:.2f} slowest "
                     "wavelengths, {:.2f} points per wavelength at the highest frequency, "
                     "arrival shift {:.3g} s, predicted misfit {:.3g}\n",
                     p.receivers_given ? std::to_string(p.receivers.size()) : "no",
                     p.receivers.size() == 1 && p.receivers_given ? "" : "s", f.name, f.distance_m,
                     f.source, f.wavelengths, f.points_per_wavelength, f.arrival_shift_s,
                     f.predicted_misfit);
    o += fmt::format("  predicted misfit (relative L2, worst receiver {}): {:.3g}: dispersion "
                     "{:.3g} (qS2 {:.3g}, qS1 {:.3g}, qP {:.3g}), boundary echoes {:.3g}{}\n",
                     r.name, p.predicted_misfit, r.dispersion_misfit, r.misfit_by_wave[0],
                     r.misfit_by_wave[1], r.misfit_by_wave[2], r.echo_misfit, echo_source(r));
  }
  return o;
}

std::string check_accuracy(const Scene &scene, const AccuracyPlan &plan, const PlanMedia &media,
                           std::ostream &log) {
  log << format_plan(plan);
  const double m = plan.predicted_misfit;
  const std::string where = plan.worst >= 0 ? plan.receivers[plan.worst].name : "";
  // Where the echo is the larger part, the layers are the remedy, not the spacing.
  std::string echo;
  if (plan.worst >= 0) {
    const ReceiverAccuracy &r = plan.receivers[plan.worst];
    if (r.echo_misfit >= r.dispersion_misfit)
      echo = fmt::format("; there the boundaries' echo is {:.3g} on its own{}: thicker absorbing "
                         "layers (boundary.thickness) or faces farther away lower it, a finer "
                         "spacing does not",
                         r.echo_misfit, echo_source(r));
  }
  if (scene.accuracy.require && m > *scene.accuracy.require) {
    const double a = recommended_spacing(media, *scene.accuracy.require);
    throw InputError(fmt::format(
        "accuracy.require: the predicted misfit {:.3g} (at receiver {}) exceeds {}{}; allowed: a "
        "scene predicted to meet it, e.g. grid.spacing = {:.4g} m (dt {:.4g} s), or a larger "
        "accuracy.require",
        m, where, *scene.accuracy.require, echo, a,
        plan_time_step(media, a, *scene.accuracy.require).dt));
  }
  if (m > scene.accuracy.warn) {
    const double a = recommended_spacing(media, scene.accuracy.warn);
    const std::string w =
        echo.empty() ? fmt::format("predicted misfit {:.3g} (at receiver {}) exceeds "
                                   "accuracy.warn = {}; grid.spacing = {:.4g} m would meet it",
                                   m, where, scene.accuracy.warn, a)
                     : fmt::format("predicted misfit {:.3g} (at receiver {}) exceeds "
                                   "accuracy.warn = {}{}",
                                   m, where, scene.accuracy.warn, echo);
    // Once, on stderr: the log is stdout, which a terminal shows beside it
    // (the output file keeps it as its accuracy_warning attribute).
    std::cerr << "dlm: warning: " << w << "\n";
    return w;
  }
  return "";
}

int run_plan(const PlanOptions &opt, std::ostream &out) {
  double chosen = 0;
  const Scene scene = load_planned_scene(opt.scene, opt.overrides, &chosen);
  // The run's own limit (the assembled operator's included) and dt; the
  // trade-off rows scale that limit with the spacing.
  std::ostringstream limit_log;
  const SceneMedium sm = build_scene_medium(scene);
  const PlanMedia media(scene, scene_dt_limit(scene, sm, limit_log));
  const double a = scene.grid.spacing;
  const double target = scene.accuracy.target;
  const TimeStep ts = plan_time_step(media, a, target);
  const double dt = ts.dt;
  const AccuracyPlan plan = plan_accuracy(media, a, dt);
  const double rec = recommended_spacing(media, target);
  const double rec_dt = plan_time_step(media, rec, target).dt;
  const double rate = measure_update_rate(scene);
  std::vector<TradeoffRow> rows;
  for (double f : {0.5, 0.7, 1.0, 1.4, 2.0})
    rows.push_back(tradeoff_row(media, a * f, rate));
  const TradeoffRow here = rows[2]; // the scene's own: the run's dt
  if (opt.json) {
    std::string o = "{\n";
    o += fmt::format("  \"scene\": {},\n  \"spacing_m\": {},\n  \"spacing_auto\": {},\n  "
                     "\"dt_s\": {},\n",
                     json_string(scene.path), jnum(a), chosen > 0 ? "true" : "false", jnum(dt));
    o += fmt::format("  \"time_step\": {{\"dt_s\": {}, \"fraction_of_limit\": {}, \"limit_s\": "
                     "{}, \"limit\": \"{}\", \"dt_max_s\": {}, \"rule\": \"{}\", "
                     "\"margin\": {}, \"target\": {}, \"predicted_misfit\": {}, \"why\": {}}},\n",
                     jnum(dt), jnum(ts.fraction), jnum(ts.limit),
                     ts.assembled_limit ? "assembled operator" : "certified dt_max",
                     jnum(sm.dt_max), rule_name(ts.rule), jnum(kDtMargin), jnum(ts.target),
                     jnum(ts.predicted_misfit), json_string(describe_time_step(ts)));
    o += "  \"media\": [";
    for (std::size_t q = 0; q < plan.media.size(); ++q) {
      const auto &m = plan.media[q];
      o += fmt::format("{}\n    {{\"name\": {}, \"slowest_velocity_m_s\": {}, \"wave\": \"{}\", "
                       "\"direction\": [{}, {}, {}], \"points_per_wavelength\": {}, "
                       "\"phase_error\": {}, \"group_error\": {}}}",
                       q ? "," : "", json_string(m.name), jnum(m.slowest.velocity),
                       wave_name(m.slowest.sheet), jnum(m.slowest.direction[0]),
                       jnum(m.slowest.direction[1]), jnum(m.slowest.direction[2]), jnum(m.ppw),
                       jnum(m.phase_error), jnum(m.group_error));
    }
    o += "\n  ],\n  \"sources\": [";
    for (std::size_t s = 0; s < plan.sources.size(); ++s) {
      const auto &src = plan.sources[s];
      o += fmt::format("{}\n    {{\"wavelet\": \"{}\", \"f_peak_hz\": {}, \"f_max_hz\": {}, "
                       "\"spectrum_fraction\": {}, \"samples_per_period\": {}, \"dt_samples\": "
                       "{}, \"time_step_error\": {}}}",
                       s ? "," : "", src.band.wavelet, jnum(src.band.f_peak), jnum(src.band.f_max),
                       jnum(src.band.fraction), jnum(src.samples_per_period),
                       src.dt_samples ? "true" : "false", jnum(src.time_step_error));
    }
    o += fmt::format("\n  ],\n  \"receivers_given\": {},\n  \"receivers\": [",
                     plan.receivers_given ? "true" : "false");
    for (std::size_t i = 0; i < plan.receivers.size(); ++i) {
      const auto &r = plan.receivers[i];
      o += fmt::format("{}\n    {{\"name\": {}, \"source\": {}, \"distance_m\": {}, "
                       "\"wavelengths\": {}, \"points_per_wavelength\": {}, \"arrival_shift_s\": "
                       "{}, \"misfit_by_wave\": {{\"qS2\": {}, \"qS1\": {}, \"qP\": {}}}, "
                       "\"dispersion_misfit\": {}, \"echo\": {{\"misfit\": {}, \"face\": {}, "
                       "\"via_free_surface\": {}, \"wave\": \"{}\", \"angle_deg\": {}, "
                       "\"share\": {}}}, \"predicted_misfit\": {}}}",
                       i ? "," : "", json_string(r.name), r.source, jnum(r.distance_m),
                       jnum(r.wavelengths), jnum(r.points_per_wavelength), jnum(r.arrival_shift_s),
                       jnum(r.misfit_by_wave[0]), jnum(r.misfit_by_wave[1]),
                       jnum(r.misfit_by_wave[2]), jnum(r.dispersion_misfit), jnum(r.echo_misfit),
                       r.echo_face >= 0 ? json_string(kFaceNames[r.echo_face]) : "null",
                       r.echo_via_surface ? "true" : "false", wave_name(r.echo_sheet),
                       jnum(r.echo_angle_deg), jnum(r.echo_share), jnum(r.predicted_misfit));
    }
    o += fmt::format("\n  ],\n  \"predicted_misfit\": {},\n  \"worst_receiver\": {},\n  "
                     "\"target\": {},\n  \"recommended_spacing_m\": {},\n  "
                     "\"recommended_dt_s\": {},\n  \"particle_updates_per_s\": {},\n  "
                     "\"cost\": {{\"particles\": {}, \"steps\": {}, \"memory_bytes\": {}, "
                     "\"wall_s\": {}}},\n  \"tradeoff\": [",
                     jnum(plan.predicted_misfit),
                     plan.worst >= 0 ? json_string(plan.receivers[plan.worst].name) : "null",
                     jnum(target), jnum(rec), jnum(rec_dt), jnum(rate), jnum(here.particles),
                     jnum(here.steps), jnum(here.memory_bytes), jnum(here.wall_s));
    for (std::size_t i = 0; i < rows.size(); ++i)
      o += fmt::format("{}\n    {{\"spacing_m\": {}, \"dt_s\": {}, \"predicted_misfit\": {}, "
                       "\"particles\": {}, \"steps\": {}, \"memory_bytes\": {}, \"wall_s\": {}}}",
                       i ? "," : "", jnum(rows[i].spacing), jnum(rows[i].dt),
                       jnum(rows[i].predicted_misfit), jnum(rows[i].particles), jnum(rows[i].steps),
                       jnum(rows[i].memory_bytes), jnum(rows[i].wall_s));
    o += "\n  ]\n}\n";
    out << o;
  } else {
    if (chosen > 0)
      out << fmt::format("grid.spacing = \"auto\": {:.4g} m, the coarsest spacing predicted to "
                         "meet accuracy.target = {}\n",
                         chosen, target);
    out << describe_time_step(ts) << "\n";
    out << format_plan(plan);
    out << fmt::format("recommended spacing for a misfit of {}: {:.4g} m (dt {:.4g} s)\n", target,
                       rec, rec_dt);
    out << fmt::format("cost at a = {:.4g} m: {:.4g} particles, {:.0f} steps, {:.3g} GiB, about "
                       "{:.3g} s on this machine ({:.3g} M particle updates/s measured)\n",
                       a, here.particles, here.steps, here.memory_bytes / 1073741824.0, here.wall_s,
                       rate / 1e6);
    out << "speed-accuracy trade-off (same extent, dt = the scene's rule):\n";
    out << "  spacing_m     dt_s  predicted_misfit   particles    steps  memory_GiB    wall_s\n";
    for (const auto &r : rows)
      out << fmt::format("  {:9.4g} {:8.3g} {:17.3g} {:11.4g} {:8.0f} {:11.3g} {:9.3g}\n",
                         r.spacing, r.dt, r.predicted_misfit, r.particles, r.steps,
                         r.memory_bytes / 1073741824.0, r.wall_s);
  }
  if (!opt.plot.empty()) {
    const std::filesystem::path csv =
        std::filesystem::temp_directory_path() / fmt::format("dlm_plan_{}.csv", ::getpid());
    {
      std::ofstream f(csv);
      f << "spacing_m,dt_s,predicted_misfit,particles,steps,memory_bytes,wall_s\n";
      for (const auto &r : rows)
        f << fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", r.spacing, r.dt,
                         r.predicted_misfit, r.particles, r.steps, r.memory_bytes, r.wall_s);
    }
    // Debian's own python3 has matplotlib (scripts/setup.sh installs it there).
    const std::string cmd =
        fmt::format("{} '{}/scripts/plot_tradeoff.py' '{}' '{}' {}",
                    std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3",
                    DLM_SOURCE_DIR, csv.string(), opt.plot, jnum(target));
    const int rc = std::system(cmd.c_str());
    std::filesystem::remove(csv);
    if (rc != 0) {
      std::cerr << "dlm: error: --plot: '" << opt.plot
                << "' could not be drawn (python3 with matplotlib; command: " << cmd << ")\n";
      return 3;
    }
  }
  return 0;
}

} // namespace dlm
