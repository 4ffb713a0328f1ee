// dlm_stability: runs pushed until they fail, each beside the stability
// certificate's verdict: the data of "Stability where methods fail" in
// perf/RESULTS.md.
//   dlm_stability [--csv FILE] [--groups dt,poisson,aniso,contrast,drift,precision]
//   dlm_stability [--csv FILE] --groups margin   (the planned time step's margin)
//
// Every box run starts from random displacements at rest in a periodic box (no
// sources, no absorbing layers). Verlet conserves its discrete energy E exactly
// for ANY symmetric operator and time step, so an unstable run keeps E: its
// kinetic part K grows and its potential part, no longer positive, falls by as
// much. A blow-up is therefore measured as growth of K / E0 (K = 0 at the
// start), and E / E0 - 1 is the rounding of the conservation law.
#include "dlm/core/lanczos.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/run/operator_limit.hpp"
#include "dlm/scene/absorbing.hpp"
#include "dlm/verify/verify.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

using namespace dlm;
using Space = Kokkos::DefaultExecutionSpace;

namespace {

constexpr double kBlowUp = 1e6;  // K / E0 that counts as a blow-up
constexpr double kStopAt = 1e20; // a growing run stops here: the fit wants decades
constexpr double kAmp = 1e-3;    // m, random initial displacement (linear: any value)

const double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class F> void for_sites(const FccLayout &L, F &&f) {
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m)
        f(i, j, FccLayout::k_of(i, j, m), L.index(i, j, m));
}

// Normal random displacements at rest: u(t - dt) = u(t).
template <class Scalar> void random_at_rest(State<Scalar, Space> &st, unsigned seed) {
  auto ux = Kokkos::create_mirror_view(st.ux), uy = Kokkos::create_mirror_view(st.uy),
       uz = Kokkos::create_mirror_view(st.uz), px = Kokkos::create_mirror_view(st.px),
       py = Kokkos::create_mirror_view(st.py), pz = Kokkos::create_mirror_view(st.pz);
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  for_sites(st.layout, [&](int, int, int, int s) {
    ux(s) = px(s) = Scalar(kAmp * nd(gen));
    uy(s) = py(s) = Scalar(kAmp * nd(gen));
    uz(s) = pz(s) = Scalar(kAmp * nd(gen));
  });
  Kokkos::deep_copy(st.ux, ux);
  Kokkos::deep_copy(st.uy, uy);
  Kokkos::deep_copy(st.uz, uz);
  Kokkos::deep_copy(st.px, px);
  Kokkos::deep_copy(st.py, py);
  Kokkos::deep_copy(st.pz, pz);
}

// Amplification |mu| per Verlet step of a mode with w^2 dt^2 = lambda dt^2 / m:
// mu solves mu^2 - (2 - w^2 dt^2) mu + 1 = 0; 1 while |2 - w^2 dt^2| <= 2.
double verlet_amplification(double w2dt2) {
  const double b = std::abs(2.0 - w2dt2);
  return b <= 2.0 ? 1.0 : 0.5 * (b + std::sqrt(b * b - 4.0));
}

// The eigenvalues of D(k) (N/m) over the wavevectors a periodic box of n cubic
// points holds, k = 2 pi q / (n a): the modes a box run actually has.
// Reciprocal-lattice vectors (k a / pi integers of one parity) are the rigid
// modes and skipped.
std::vector<double> box_eigenvalues(const Medium &med, double a, const std::array<int, 3> &n) {
  const StiffnessInversion inv(a);
  const Stencil st = build_stencil(inv.springs(), inv.solve(med));
  std::vector<double> lambda;
  for (int q0 = 0; q0 < n[0]; ++q0)
    for (int q1 = 0; q1 < n[1]; ++q1)
      for (int q2 = 0; q2 < n[2]; ++q2) {
        const int q[3] = {q0, q1, q2};
        int parity = -1;
        bool rigid = true;
        for (int c = 0; c < 3 && rigid; ++c) {
          if ((2 * q[c]) % n[c] != 0) {
            rigid = false;
          } else {
            const int t = ((2 * q[c]) / n[c]) & 1;
            rigid = parity < 0 || t == parity;
            parity = t;
          }
        }
        if (rigid)
          continue;
        const Vec3 k =
            (2.0 * M_PI / a) * Vec3(double(q0) / n[0], double(q1) / n[1], double(q2) / n[2]);
        const Vec3 e = dynamical_eigenvalues(st, a, k);
        lambda.insert(lambda.end(), {e[0], e[1], e[2]});
      }
  return lambda;
}

struct BoxExtremes {
  double lambda_min = INFINITY, lambda_max = -INFINITY; // N/m
};
BoxExtremes box_extremes(const std::vector<double> &lambda) {
  BoxExtremes b;
  for (double l : lambda) {
    b.lambda_min = std::min(b.lambda_min, l);
    b.lambda_max = std::max(b.lambda_max, l);
  }
  return b;
}

// Theory for a box run: growth of K per step, 2 ln |mu| of the box's fastest
// growing mode (a negative eigenvalue, or the top one beyond dt_max).
double theory_rate_per_step(const BoxExtremes &b, double mass, double dt) {
  const double dt2 = dt * dt / mass;
  return 2.0 * std::log(std::max(verlet_amplification(b.lambda_min * dt2),
                                 verlet_amplification(b.lambda_max * dt2)));
}

// The same with every growing mode of the box, not just the fastest: white
// noise at rest gives each mode the same amplitude A, of which the growing
// root mu takes A mu / (1 + mu), so K(n) ~ sum ((mu - 1) / (mu + 1))^2 mu^(2n).
// Returns the mean d ln K / d step over [n_end - window, n_end] (what the fit
// over the run's last decades sees); 0 without growing modes.
double band_rate_per_step(const std::vector<double> &lambda, double mass, double dt, double n_end,
                          double window) {
  std::vector<std::pair<double, double>> modes; // (ln weight, ln |mu|)
  for (double l : lambda) {
    const double w2dt2 = l * dt * dt / mass, b = 2.0 - w2dt2;
    if (std::abs(b) <= 2.0)
      continue;
    const double mu = b > 0 ? 0.5 * (b + std::sqrt(b * b - 4)) : 0.5 * (b - std::sqrt(b * b - 4));
    modes.emplace_back(2.0 * std::log(std::abs((mu - 1) / (mu + 1))), std::log(std::abs(mu)));
  }
  if (modes.empty() || !(window > 0))
    return 0.0;
  auto ln_K = [&](double n) { // log-sum-exp
    double top = -INFINITY;
    for (const auto &[lw, lm] : modes)
      top = std::max(top, lw + 2 * n * lm);
    double sum = 0;
    for (const auto &[lw, lm] : modes)
      sum += std::exp(lw + 2 * n * lm - top);
    return top + std::log(sum);
  };
  return (ln_K(n_end) - ln_K(n_end - window)) / window;
}

struct BoxRun {
  long steps = 0;        // steps taken
  long blowup_step = -1; // first sampled step with K / E0 > kBlowUp (or non-finite)
  bool nonfinite = false;
  double max_rel_dE = 0;       // max |E / E0 - 1| over the samples
  double max_dE_over_K = 0;    // max |E - E0| / max(K, E0): conservation against the energy scale
  double ke_growth = 0;        // max K / E0
  double rate_per_step = kNaN; // fitted d ln K / d step over its last 4 decades above 100 E0
  double wall_s = 0;
};

// A periodic-box run from a random state at rest. Energy is sampled at every
// step up to `dense` (fast blow-ups), then every `every` steps, and at every
// step again once K passes 100 E0 (for the fit).
template <class Scalar>
BoxRun run_box(const SiteMedium &sm, double dt, long max_steps, long dense, long every,
               unsigned seed = 1) {
  EngineOptions opt;
  opt.dt = dt;
  opt.grid.periodic = {true, true, true};
  Engine<Scalar, Space> eng(sm, opt);
  random_at_rest(eng.state(), seed);
  BoxRun r;
  const auto t0 = std::chrono::steady_clock::now();
  const double E0 = eng.energy().total();
  std::vector<std::pair<double, double>> growth; // (step, ln K/E0) while K > 100 E0
  for (long n = 1; n <= max_steps; ++n) {
    eng.step();
    r.steps = n;
    if (!(n <= dense || n % every == 0 || n == max_steps || !growth.empty()))
      continue;
    const auto e = eng.energy();
    const double K = e.kinetic / E0, E = e.total() / E0;
    if (!std::isfinite(K) || !std::isfinite(E)) {
      r.nonfinite = true;
      if (r.blowup_step < 0)
        r.blowup_step = n;
      break;
    }
    r.max_rel_dE = std::max(r.max_rel_dE, std::abs(E - 1.0));
    r.max_dE_over_K = std::max(r.max_dE_over_K, std::abs(E - 1.0) / std::max(K, 1.0));
    r.ke_growth = std::max(r.ke_growth, K);
    if (K > 1e2)
      growth.emplace_back(double(n), std::log(K));
    if (K > kBlowUp && r.blowup_step < 0)
      r.blowup_step = n;
    if (K > kStopAt)
      break;
  }
  Space().fence();
  r.wall_s = seconds_since(t0);
  // Least-squares slope over the last four decades, where the fastest mode
  // dominates; what is left of the slower ones, band_rate_per_step models.
  if (!growth.empty()) {
    const double top = growth.back().second;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int cnt = 0;
    for (const auto &[x, y] : growth)
      if (y >= top - std::log(1e4)) {
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        ++cnt;
      }
    if (cnt >= 3)
      r.rate_per_step = (cnt * sxy - sx * sy) / (cnt * sxx - sx * sx);
  }
  return r;
}

// Two materials in a periodic box: `upper` for k in [nz/2, nz), `lower`
// below, so two interfaces (mid-z and the periodic seam at k = 0).
SiteMedium two_half_spaces(const Medium &lower, const Medium &upper, double a,
                           const std::array<int, 3> &n) {
  SiteMedium sm;
  sm.rep = Representation::Indexed;
  sm.spacing = a;
  sm.layout = FccLayout(n[0], n[1], n[2]);
  const StiffnessInversion inv(a);
  for (const Medium *m : {&lower, &upper}) {
    sm.table.push_back(inv.solve(*m));
    sm.table_mass.push_back(m->rho * inv.springs().volume_per_particle());
  }
  const FccLayout &L = sm.layout;
  sm.index.assign(L.padded_size(), 0);
  for (int i = -2; i < L.nx + 2; ++i)
    for (int j = -2; j < L.ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const int k = ((FccLayout::k_of(i, j, m) % L.nz) + L.nz) % L.nz; // periodic image
        sm.index[L.index(i, j, m)] = k >= L.nz / 2 ? 1 : 0;
      }
  return sm;
}

// Extreme eigenvalues (1/s^2) of M^-1 K for the engine's medium: Lanczos in
// the M inner product on the engine's own accelerations (a = -M^-1 K u), full
// reorthogonalisation, rigid translations projected out. Ritz values lie
// inside the spectrum, so a negative one proves a growing mode, and
// 2 / sqrt(largest) bounds dt_max from above.
RitzValues lanczos_extremes(Engine<double, Space> &eng, int iterations, unsigned seed) {
  const FccLayout L = eng.layout();
  std::vector<int> site;
  std::vector<double> mass;
  for_sites(L, [&](int, int, int, int s) {
    site.push_back(s);
    mass.push_back(eng.mass_at(s));
  });
  const std::size_t ns = site.size(), n = 3 * ns;
  LanczosOperator op;
  op.full_reorthogonalisation = true;
  op.dot = [&](const std::vector<double> &x, const std::vector<double> &y) {
    double d = 0;
    for (std::size_t e = 0; e < n; ++e)
      d += mass[e / 3] * x[e] * y[e];
    return d;
  };
  double total_mass = 0;
  for (double m : mass)
    total_mass += m;
  op.project = [&](std::vector<double> &x) {
    for (int c = 0; c < 3; ++c) {
      double t = 0;
      for (std::size_t e = 0; e < ns; ++e)
        t += mass[e] * x[3 * e + c];
      t /= total_mass;
      for (std::size_t e = 0; e < ns; ++e)
        x[3 * e + c] -= t;
    }
  };
  auto &st = eng.state();
  auto hx = Kokkos::create_mirror_view(st.ux), hy = Kokkos::create_mirror_view(st.uy),
       hz = Kokkos::create_mirror_view(st.uz);
  op.apply = [&](const std::vector<double> &x, std::vector<double> &y) {
    for (std::size_t e = 0; e < ns; ++e) {
      hx(site[e]) = x[3 * e];
      hy(site[e]) = x[3 * e + 1];
      hz(site[e]) = x[3 * e + 2];
    }
    Kokkos::deep_copy(st.ux, hx);
    Kokkos::deep_copy(st.uy, hy);
    Kokkos::deep_copy(st.uz, hz);
    const auto acc = eng.accelerations();
    for (std::size_t e = 0; e < ns; ++e)
      for (int c = 0; c < 3; ++c)
        y[3 * e + c] = -acc[c][site[e]];
  };
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  std::vector<double> v(n);
  for (auto &x : v)
    x = nd(gen);
  return lanczos(op, std::move(v), iterations);
}

// Normal-incidence reflection of a plane P pulse (a z force on every site of
// one lattice plane of a 4 x 4 x nz periodic box; Ricker at ppw points per P
// wavelength) at the interface k = nz/2. The reflected pulse is the
// two-media trace minus the one-medium trace at a plane between source and
// interface; it is compared with the one-medium pulse after the same path
// length: `projection` = <refl, inc> / <inc, inc> (the in-phase part) and
// `amplitude` = |refl| / |inc| with the projection's sign.
struct Reflection {
  double projection = 0, amplitude = 0;
};
Reflection plane_reflection(const Medium &m1, const Medium &m2, double a, double dt, double ppw) {
  const int nz = 1000, k_src = 250, k_rec = 350, path = 2 * (nz / 2 - k_rec) + (k_rec - k_src);
  const double vp = std::sqrt(m1.C(2, 2) / m1.rho), f0 = vp / (ppw * a), t0 = 1.2 / f0;
  // Ends before the next arrival (the downgoing pulse reflected at k = 0, 600 planes).
  const long steps = long(std::ceil((t0 + (path + 120) * a / vp) / dt));
  auto plane = [&](int k) {
    std::vector<std::array<int, 3>> s;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        if (((i + j + k) & 1) == 0)
          s.push_back({i, j, k});
    return s;
  };
  auto traces = [&](const Medium &upper, const std::vector<int> &rec_planes) {
    EngineOptions opt;
    opt.dt = dt;
    opt.grid.periodic = {true, true, true};
    Engine<float, Space> eng(two_half_spaces(m1, upper, a, {4, 4, nz}), opt);
    std::vector<SiteForce> src;
    for (const auto &s : plane(k_src))
      src.push_back({s, {0.0, 0.0, 1e10}});
    eng.add_source(src);
    std::vector<std::vector<SiteWeight>> rw;
    for (int k : rec_planes) {
      const auto sites = plane(k);
      std::vector<SiteWeight> w;
      for (const auto &s : sites)
        w.push_back({s, 1.0 / sites.size()});
      rw.push_back(w);
    }
    eng.set_receivers(rw, int(steps) + 1);
    record_ricker(eng, steps, dt, f0, t0);
    return eng.recorded();
  };
  const auto one = traces(m1, {k_rec, k_src + path});
  const auto two = traces(m2, {k_rec});
  double rr = 0, ri = 0, ii = 0;
  for (long s = 0; s <= steps; ++s) {
    const double refl = double(two(2, s)) - one(2, s), inc = one(5, s);
    rr += refl * refl;
    ri += refl * inc;
    ii += inc * inc;
  }
  Reflection r;
  r.projection = ri / ii;
  r.amplitude = std::copysign(std::sqrt(rr / ii), ri);
  return r;
}

// stokes_misfit puts its source at cubic point (half, half, half), which is a
// lattice site only when half is even; otherwise the engine takes a
// neighbouring site and receivers with an odd z offset end up 2 a off their
// reference position. The absorbing thickness enters half, so 20 or 21
// sites puts the source on a site. (Same arithmetic as verify.hpp.)
int stokes_half(const StokesCase &c) {
  const double a = c.spacing, f0 = c.vs / (c.ppw * a), t0 = 1.2 / f0;
  const double R = c.offset_wavelengths * c.ppw * a;
  const double t_end = R / c.vs + t0 + 1.5 / f0;
  return int(std::ceil(0.5 * (c.vp * t_end + R) / a)) + c.absorbing + 2;
}
StokesCase source_on_site(StokesCase c) {
  if (stokes_half(c) % 2 != 0)
    c.absorbing += 1;
  return c;
}

// The receiver traces of stokes_misfit's point-force geometry (same domain,
// source and receivers), for comparing float with double sample by sample.
template <class Scalar> std::vector<double> point_force_traces(const StokesCase &c) {
  const double a = c.spacing, f0 = c.vs / (c.ppw * a), t0 = 1.2 / f0;
  const double R = c.offset_wavelengths * c.ppw * a;
  const double t_end = R / c.vs + t0 + 1.5 / f0;
  const int half = int(std::ceil(0.5 * (c.vp * t_end + R) / a)) + c.absorbing + 2;
  const int n = 2 * half + 2;
  const Medium med = isotropic(c.vp, c.vs, c.rho);
  const StiffnessInversion inv(a);
  const double dt = c.dt_fraction * certify(med, inv, inv.solve(med)).dt_max;
  EngineOptions opt;
  opt.dt = dt;
  opt.absorber.thickness = {c.absorbing, c.absorbing, c.absorbing,
                            c.absorbing, c.absorbing, c.absorbing};
  opt.absorber.sponge_eta_max = absorbing_eta_max(kDefaultAbsorbingStrength, c.absorbing, c.vp, a);
  Engine<Scalar, Space> eng(uniform_site_medium(med, a, {n, n, n}), opt);
  const std::array<int, 3> s0{half, half, half};
  eng.add_source({SiteForce{s0, {0.0, 0.0, 1e10}}});
  std::vector<std::vector<SiteWeight>> rw;
  for (const auto &d :
       std::vector<std::array<double, 3>>{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {2, 0, 1}}) {
    const std::array<int, 3> o = site_offset_along(d, R / a);
    rw.push_back({SiteWeight{{s0[0] + o[0], s0[1] + o[1], s0[2] + o[2]}, 1.0}});
  }
  const long steps = long(std::ceil(t_end / dt));
  eng.set_receivers(rw, int(steps) + 1);
  record_ricker(eng, steps, dt, f0, t0);
  const auto rec = eng.recorded();
  std::vector<double> out;
  for (std::size_t r = 0; r < rec.extent(0); ++r)
    for (std::size_t s = 0; s < rec.extent(1); ++s)
      out.push_back(rec(r, s));
  return out;
}

// One line of the CSV. Group-specific values go to `notes` as key=value;...
struct Row {
  std::string group, label, scalar = "float", box;
  double dt_ratio = kNaN, dt = kNaN, dt_max = kNaN, courant = kNaN;
  int cert_stable = -1;
  double min_eig_ratio = kNaN, cert_rate = kNaN; // certificate: amplitude growth, 1/s
  BoxRun run;
  bool has_run = false;
  double theory_rate = kNaN; // d ln K / d step, Verlet on the box's modes
  std::string notes;
};

class Table {
public:
  explicit Table(const std::string &path) {
    if (path.empty())
      return;
    out_.open(path);
    out_ << "group,case,scalar,box,dt_over_dtmax,dt_s,dt_max_s,courant,cert_stable,min_eig_ratio,"
            "cert_rate_per_s,steps,blowup_step,nonfinite,max_rel_dE,max_dE_over_K,ke_growth,"
            "meas_rate_per_step,theory_rate_per_step,wall_s,notes\n";
  }
  void add(const Row &r) {
    std::printf("%-9s %-30s %-6s", r.group.c_str(), r.label.c_str(), r.scalar.c_str());
    if (r.cert_stable == 1)
      std::printf(" cert stable (min/max %.3g)", r.min_eig_ratio);
    else if (r.cert_stable == 0)
      std::printf(" cert REFUSED (min/max %.3g, growth %.4g/s)", r.min_eig_ratio, r.cert_rate);
    if (r.has_run) {
      std::printf(" | %s dt/dt_max %.3g: %ld steps, ", r.box.c_str(), r.dt_ratio, r.run.steps);
      if (r.run.blowup_step >= 0)
        std::printf("BLOW-UP at step %ld, ", r.run.blowup_step);
      std::printf("max|E/E0-1| %.3g (/K %.3g), K/E0 max %.3g, rate/step %.4g (theory %.4g), "
                  "%.1f s",
                  r.run.max_rel_dE, r.run.max_dE_over_K, r.run.ke_growth, r.run.rate_per_step,
                  r.theory_rate, r.run.wall_s);
    }
    if (!r.notes.empty())
      std::printf(" | %s", r.notes.c_str());
    std::printf("\n");
    std::fflush(stdout);
    if (!out_)
      return;
    auto num = [&](double x) { return std::isfinite(x) ? fmt(x) : std::string(); };
    out_ << r.group << "," << r.label << "," << r.scalar << "," << r.box << "," << num(r.dt_ratio)
         << "," << num(r.dt) << "," << num(r.dt_max) << "," << num(r.courant) << ","
         << (r.cert_stable < 0 ? "" : std::to_string(r.cert_stable)) << "," << num(r.min_eig_ratio)
         << "," << num(r.cert_rate) << ",";
    if (r.has_run)
      out_ << r.run.steps << "," << r.run.blowup_step << "," << int(r.run.nonfinite) << ","
           << fmt(r.run.max_rel_dE) << "," << fmt(r.run.max_dE_over_K) << ","
           << fmt(r.run.ke_growth) << "," << num(r.run.rate_per_step) << "," << num(r.theory_rate)
           << "," << fmt(r.run.wall_s);
    else
      out_ << ",,,,,,,,";
    out_ << ",\"" << r.notes << "\"\n";
    out_.flush();
  }
  static std::string fmt(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", x);
    return b;
  }

private:
  std::ofstream out_;
};

std::string kv(const std::string &k, double v) { return k + "=" + Table::fmt(v) + ";"; }

void fill_certificate(Row &r, const Certificate &c) {
  r.cert_stable = c.stable ? 1 : 0;
  r.min_eig_ratio = c.min_eig_ratio;
  r.cert_rate = c.growth_rate;
  r.dt_max = c.dt_max;
  r.courant = c.courant;
}

std::string box_name(const std::array<int, 3> &n) {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

// A uniform medium's box run at dt = ratio dt_max, with the certificate and theory.
template <class Scalar>
Row uniform_row(const std::string &group, const std::string &label, const Medium &med, double ratio,
                const std::array<int, 3> &n, long max_steps, long dense, long every) {
  const double a = 10.0;
  const StiffnessInversion inv(a);
  const Certificate cert = certify(med, inv, inv.solve(med));
  Row r;
  r.group = group;
  r.label = label;
  r.scalar = sizeof(Scalar) == 4 ? "float" : "double";
  r.box = box_name(n);
  fill_certificate(r, cert);
  r.dt_ratio = ratio;
  r.dt = ratio * cert.dt_max;
  const std::vector<double> lambda = box_eigenvalues(med, a, n);
  const BoxExtremes ext = box_extremes(lambda);
  r.theory_rate = theory_rate_per_step(ext, cert.mass, r.dt);
  r.run = run_box<Scalar>(uniform_site_medium(med, a, n), r.dt, max_steps, dense, every);
  r.has_run = true;
  r.notes = kv("box_min_eig_ratio", ext.lambda_min / ext.lambda_max);
  if (std::isfinite(r.run.rate_per_step)) // the fit's window: its last four decades
    r.notes +=
        kv("band_rate_per_step", band_rate_per_step(lambda, cert.mass, r.dt, double(r.run.steps),
                                                    std::log(1e4) / r.run.rate_per_step));
  return r;
}

void group_dt(Table &t) {
  const std::array<int, 3> n{32, 32, 32};
  const std::pair<const char *, Medium> media[] = {
      {"isotropic", isotropic(3000, 1700, 2400)},
      {"igel1995", igel1995(3000, 2400, VoigtOrder::Standard)}};
  for (const auto &[name, med] : media)
    for (double ratio : {0.5, 0.9, 0.99, 1.01, 1.05, 1.2}) {
      Row r = uniform_row<float>("dt", name, med, ratio, n, 20000, 2000, 100);
      r.notes += ratio <= 1.0 ? "verdict=stable: dt <= dt_max;" : "verdict=unstable: dt > dt_max;";
      t.add(r);
    }
}

void group_poisson(Table &t) {
  const std::array<int, 3> n{32, 32, 32};
  const double vs = 1700, rho = 2400, a = 10;
  for (double nu : {0.25, 0.4, 0.45, 0.49, 0.499, 0.4999}) {
    const double vp = vs * std::sqrt((2 - 2 * nu) / (1 - 2 * nu));
    const Medium med = isotropic(vp, vs, rho);
    char label[64];
    std::snprintf(label, sizeof label, "nu=%g", nu);
    Row r = uniform_row<float>("poisson", label, med, 0.5, n, 20000, 0, 100);
    const StiffnessInversion inv(a);
    const PhaseError pe = phase_error(med, inv, inv.solve(med), 10, 400);
    r.notes +=
        kv("nu", nu) + kv("vp", vp) + kv("vp_over_vs", vp / vs) + kv("qS2", pe.mean[0]) +
        kv("qS1", pe.mean[1]) + kv("qP", pe.mean[2]) +
        kv("qP_same_frequency", phase_error(med, inv, inv.solve(med), 10 * vp / vs, 400).mean[2]) +
        kv("steps_per_S_period", (10 * a / vs) / r.dt);
    // Stokes at 10 points per S wavelength: its domain and step count both
    // grow with vp/vs (cost ~ (vp/vs)^4), so only where it stays affordable.
    StokesCase c;
    c.vp = vp;
    c.vs = vs;
    c.rho = rho;
    c.ppw = 10;
    c.spacing = a;
    c = source_on_site(c);
    const double f0 = c.vs / (c.ppw * a), t_end = 1.5 * c.ppw * a / c.vs + 2.7 / f0;
    const int points = 2 * stokes_half(c) + 2;
    const double updates = 0.5 * double(points) * points * points * std::ceil(t_end / r.dt);
    // ~70 M updates/s for big float grids on this machine (perf/accuracy.csv)
    const double est_s = updates / 70e6;
    if (est_s < 60) {
      const StokesResult s = stokes_misfit<float, Space>(c);
      r.notes += kv("stokes_misfit", s.misfit) + kv("stokes_points", s.points) +
                 kv("stokes_steps", double(s.steps)) + kv("stokes_wall_s", s.wall_s) +
                 kv("stokes_absorbing", c.absorbing) +
                 kv("stokes_source_on_site", (s.points / 2 - 1) % 2 == 0 ? 1 : 0);
    } else {
      r.notes += kv("stokes_skipped_est_s", est_s) + kv("stokes_points", points);
    }
    t.add(r);
  }
}

// The aniso group's Thomsen VTI sequences (vp0 3000, rho 2400), toward the
// certificate's refusal.
struct AnisoSeq {
  const char *name;
  double vs0;
  bool eps, delta, gamma; // which of epsilon, delta, gamma take the value
  std::vector<double> values;
  Medium medium(double v) const {
    return vti_thomsen(3000, vs0, 2400, eps ? v : 0, delta ? v : 0, gamma ? v : 0);
  }
  std::string label(double v) const {
    char b[64];
    std::snprintf(b, sizeof b, "%s=%g", name, v);
    return b;
  }
};
std::vector<AnisoSeq> aniso_sequences() {
  // Thresholds found by bisection on the certificate: vs0 = 1000, eps only:
  // 0.347222; vs0 = 1000, eps = gamma: 1.125; vs0 = 600, eps = gamma:
  // 0.301471; vs0 = 1700, eps only: 0.767222. Values just above them give
  // small negative eigenvalues, i.e. slow growth.
  const std::vector<double> eps_1000{0, 0.1, 0.2, 0.3, 0.3472, 0.3473, 0.35, 0.4, 0.6};
  return {
      {"vs0=1000 eps", 1000, true, false, false, eps_1000},
      {"vs0=1000 eps=gamma", 1000, true, false, true, {0.4, 1.0, 1.12, 1.13, 1.5}},
      {"vs0=600 eps=gamma", 600, true, false, true, {0.2, 0.3, 0.302, 0.35, 0.6}},
      {"vs0=1700 eps", 1700, true, false, false, {0.6, 0.76, 0.78, 1.0}},
      {"vs0=1700 delta", 1700, false, true, false, {-0.3, 0.6, 0.8}},
  };
}

void group_aniso(Table &t) {
  const std::array<int, 3> n{32, 32, 32};
  for (const auto &s : aniso_sequences())
    for (double v : s.values) {
      const Medium med = s.medium(v);
      const std::string label = s.label(v);
      try {
        validate(med);
      } catch (const InputError &e) {
        Row r;
        r.group = "aniso";
        r.label = label;
        r.notes = "invalid=C not positive definite (validate refuses);";
        t.add(r);
        continue;
      }
      Row r = uniform_row<float>("aniso", label, med, 0.5, n, 20000, 500, 100);
      const StiffnessInversion inv(10.0);
      const Certificate c = certify(med, inv, inv.solve(med));
      r.notes += kv("k_min_x", c.k_at_min[0] * 10 / M_PI) +
                 kv("k_min_y", c.k_at_min[1] * 10 / M_PI) +
                 kv("k_min_z", c.k_at_min[2] * 10 / M_PI);
      if (!c.stable) // the certificate's rate, Verlet-discretised at this dt
        r.notes += kv("cert_verlet_rate_per_step",
                      2 * std::log(verlet_amplification(c.min_eig_ratio * c.lambda_max * r.dt *
                                                        r.dt / c.mass)));
      t.add(r);
    }
}

// The contrast group's two half-spaces: below, isotropic vp 3000, vs 1700,
// rho 2400; above, its density x Z (same velocities) or its velocities x Z.
const std::array<int, 3> kContrastBox{8, 8, 32};
constexpr double kContrastSpacing = 10;
Medium contrast_lower() { return isotropic(3000, 1700, 2400); }
Medium contrast_upper(bool density, double z) {
  return density ? isotropic(3000, 1700, 2400 * z) : isotropic(3000 * z, 1700 * z, 2400);
}

void group_contrast(Table &t) {
  const std::array<int, 3> n = kContrastBox;
  const double a = kContrastSpacing;
  const Medium m1 = contrast_lower();
  const StiffnessInversion inv(a);
  const Certificate c1 = certify(m1, inv, inv.solve(m1));
  for (const char *kind : {"density", "velocity"})
    for (double z : {1.0, 2.0, 5.0, 10.0, 30.0, 100.0}) {
      const bool dens = std::string(kind) == "density";
      const Medium m2 = contrast_upper(dens, z);
      const Certificate c2 = certify(m2, inv, inv.solve(m2));
      const SiteMedium sm = two_half_spaces(m1, m2, a, n);
      Row r;
      r.group = "contrast";
      char label[64];
      std::snprintf(label, sizeof label, "%s Z2/Z1=%g", kind, z);
      r.label = label;
      r.box = box_name(n);
      r.cert_stable = c1.stable && c2.stable ? 1 : 0;
      r.min_eig_ratio = std::min(c1.min_eig_ratio, c2.min_eig_ratio);
      r.dt_max = std::min(c1.dt_max, c2.dt_max);
      r.courant = std::max(c1.courant, c2.courant);
      // The mixed operator's own spectrum (double engine, same box).
      EngineOptions lo;
      lo.dt = r.dt_max;
      lo.grid.periodic = {true, true, true};
      Engine<double, Space> leng(sm, lo);
      const RitzValues ritz = lanczos_extremes(leng, 150, 7);
      const double lanczos_dt_max = 2.0 / std::sqrt(ritz.lambda_max);
      r.notes = kv("Z", z) + kv("lanczos_min_ratio", ritz.lambda_min / ritz.lambda_max) +
                kv("lanczos_dt_max", lanczos_dt_max) +
                kv("lanczos_dt_max_over_sides", lanczos_dt_max / r.dt_max);
      if (z == 1.0) { // the Lanczos check against the uniform box's exact extremes
        const BoxExtremes b = box_extremes(box_eigenvalues(m1, a, n));
        r.notes += kv("box_dt_max", 2.0 * std::sqrt(c1.mass / b.lambda_max)) +
                   kv("box_min_ratio", b.lambda_min / b.lambda_max);
      }
      r.dt_ratio = 0.5;
      r.dt = 0.5 * r.dt_max;
      // Verlet on the mixed operator's extreme modes (Ritz values, 1/s^2).
      auto theory = [&](double dt) {
        return 2.0 * std::log(std::max(verlet_amplification(ritz.lambda_min * dt * dt),
                                       verlet_amplification(ritz.lambda_max * dt * dt)));
      };
      r.theory_rate = theory(r.dt);
      r.run = run_box<float>(sm, r.dt, 20000, 2000, 100);
      r.has_run = true;
      if (dens) { // same vp both sides: one time window serves every contrast
        const double Z1 = m1.rho * 3000, Z2 = m2.rho * 3000;
        const double dt = 0.5 * std::min(r.dt_max, lanczos_dt_max);
        for (double ppw : {20.0, 40.0}) {
          const Reflection f = plane_reflection(m1, m2, a, dt, ppw);
          const std::string tag = "refl" + std::to_string(int(ppw));
          r.notes += kv(tag + "_projection", f.projection) + kv(tag + "_amplitude", f.amplitude);
        }
        r.notes += kv("refl_theory", (Z1 - Z2) / (Z1 + Z2));
      }
      const bool blew = r.run.blowup_step >= 0;
      t.add(r);
      if (blew) { // again, at half the mixed operator's own limit
        Row r2 = r;
        r2.label += " @lanczos";
        r2.dt = 0.5 * lanczos_dt_max;
        r2.dt_ratio = r2.dt / r.dt_max;
        r2.theory_rate = theory(r2.dt);
        r2.run = run_box<float>(sm, r2.dt, 20000, 2000, 100);
        r2.notes = kv("Z", z) + "rerun=at 0.5 x Lanczos dt_max;";
        t.add(r2);
      }
    }
}

void group_drift(Table &t) {
  const std::array<int, 3> n{24, 24, 24};
  const std::pair<const char *, Medium> media[] = {
      {"isotropic", isotropic(3000, 1700, 2400)},
      {"igel1995", igel1995(3000, 2400, VoigtOrder::Standard)}};
  for (const auto &[name, med] : media)
    for (double ratio : {0.5, 0.95}) {
      t.add(uniform_row<float>("drift", name, med, ratio, n, 100000, 0, 1000));
      t.add(uniform_row<double>("drift", name, med, ratio, n, 100000, 0, 1000));
    }
}

void group_precision(Table &t) {
  // vp 3000, vs 1700, rho 2400, a = 10 m, 10 points per S wavelength
  const StokesCase c = source_on_site(StokesCase{});
  const auto tf = point_force_traces<float>(c);
  const auto td = point_force_traces<double>(c);
  double num = 0, den = 0;
  for (std::size_t e = 0; e < td.size(); ++e) {
    num += (tf[e] - td[e]) * (tf[e] - td[e]);
    den += td[e] * td[e];
  }
  const StokesResult sf = stokes_misfit<float, Space>(c);
  const StokesResult sd = stokes_misfit<double, Space>(c);
  Row r;
  r.group = "precision";
  r.label = "stokes ppw=10";
  r.scalar = "both";
  r.notes = kv("float_double_rel_l2", std::sqrt(num / den)) + kv("misfit_float", sf.misfit) +
            kv("misfit_double", sd.misfit) + kv("steps", double(sf.steps)) +
            kv("points", sf.points) + kv("absorbing", c.absorbing);
  t.add(r);
}

// The planned time step's margin (kDtMargin, include/dlm/plan/accuracy_plan.hpp)
// and 0.95 beside it, over 100 000 steps in float and double: the dt group's
// isotropic medium, Igel in both orders, the aniso group's last certified
// medium of each sequence that the certificate refuses further on (the
// fragile VTI at the refusal edge), VTI tilted by 30 and 60 degrees (the
// tests' TTI; the other groups have no tilted medium) on the 24^3 box, and
// the contrast group's density contrasts of 30 and 100 at the fraction of
// the limit dlm run plans under: the assembled operator's (operator_limit,
// the run's own Lanczos estimate, in the run's precision).
template <class Scalar> double assembled_limit(const SiteMedium &sm, double dt_max) {
  EngineOptions opt;
  opt.dt = dt_max;
  opt.grid.periodic = {true, true, true};
  Engine<Scalar, Space> eng(sm, opt);
  return std::min(dt_max, operator_limit(eng).dt_limit);
}

void group_margin(Table &t) {
  const std::array<int, 3> n{24, 24, 24}; // the drift group's 100 000-step box
  const double ratios[] = {kDtMargin, 0.95};
  std::vector<std::pair<std::string, Medium>> media{
      {"isotropic", isotropic(3000, 1700, 2400)},
      {"igel1995 voigt", igel1995(3000, 2400, VoigtOrder::Standard)},
      {"igel1995 paper", igel1995(3000, 2400, VoigtOrder::Paper)}};
  const StiffnessInversion inv(10.0);
  // 1 certified, 0 refused by the certificate, -1 not a valid medium.
  auto verdict = [&](const Medium &m) {
    try {
      validate(m);
    } catch (const InputError &) {
      return -1;
    }
    return certify(m, inv, inv.solve(m)).stable ? 1 : 0;
  };
  for (const auto &q : aniso_sequences()) {
    std::vector<int> v;
    for (double x : q.values)
      v.push_back(verdict(q.medium(x)));
    for (std::size_t i = 0; i + 1 < v.size(); ++i)
      if (v[i] == 1 && v[i + 1] == 0)
        media.emplace_back(q.label(q.values[i]), q.medium(q.values[i]));
  }
  for (double tilt : {30.0, 60.0})
    media.emplace_back("tti " + std::to_string(int(tilt)),
                       vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, tilt, 20));
  for (const auto &[name, med] : media)
    for (double ratio : ratios) {
      t.add(uniform_row<float>("margin", name, med, ratio, n, 100000, 0, 1000));
      t.add(uniform_row<double>("margin", name, med, ratio, n, 100000, 0, 1000));
    }

  const double a = kContrastSpacing;
  const Medium m1 = contrast_lower();
  const Certificate c1 = certify(m1, inv, inv.solve(m1));
  for (double z : {30.0, 100.0}) {
    const Medium m2 = contrast_upper(true, z);
    const Certificate c2 = certify(m2, inv, inv.solve(m2));
    const SiteMedium sm = two_half_spaces(m1, m2, a, kContrastBox);
    const double dt_max = std::min(c1.dt_max, c2.dt_max);
    EngineOptions lo;
    lo.dt = dt_max;
    lo.grid.periodic = {true, true, true};
    Engine<double, Space> leng(sm, lo);
    const double lanczos_dt_max = 2.0 / std::sqrt(lanczos_extremes(leng, 150, 7).lambda_max);
    for (int scalar = 0; scalar < 2; ++scalar) {
      const double limit =
          scalar == 0 ? assembled_limit<float>(sm, dt_max) : assembled_limit<double>(sm, dt_max);
      for (double ratio : ratios) {
        Row r;
        r.group = "margin";
        r.label = "density Z2/Z1=" + Table::fmt(z);
        r.scalar = scalar == 0 ? "float" : "double";
        r.box = box_name(kContrastBox);
        r.cert_stable = c1.stable && c2.stable ? 1 : 0;
        r.min_eig_ratio = std::min(c1.min_eig_ratio, c2.min_eig_ratio);
        r.dt_max = dt_max;
        r.courant = std::max(c1.courant, c2.courant);
        r.dt = ratio * limit;
        r.dt_ratio = r.dt / dt_max;
        r.run = scalar == 0 ? run_box<float>(sm, r.dt, 100000, 0, 1000)
                            : run_box<double>(sm, r.dt, 100000, 0, 1000);
        r.has_run = true;
        r.notes = kv("limit_fraction", ratio) + kv("assembled_limit_over_dt_max", limit / dt_max) +
                  kv("dt_over_lanczos150_dt_max", r.dt / lanczos_dt_max);
        t.add(r);
      }
    }
  }
}

} // namespace

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::string csv, groups = "dt,poisson,aniso,contrast,drift,precision";
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv")
      csv = argv[++i];
    else if (a == "--groups")
      groups = argv[++i];
  }
  Table t(csv);
  const auto start = std::chrono::steady_clock::now();
  std::stringstream ss(groups);
  std::string g;
  while (std::getline(ss, g, ',')) {
    const auto g0 = std::chrono::steady_clock::now();
    if (g == "dt")
      group_dt(t);
    else if (g == "poisson")
      group_poisson(t);
    else if (g == "aniso")
      group_aniso(t);
    else if (g == "contrast")
      group_contrast(t);
    else if (g == "drift")
      group_drift(t);
    else if (g == "precision")
      group_precision(t);
    else if (g == "margin")
      group_margin(t);
    else {
      std::fprintf(stderr, "dlm_stability: unknown group '%s'\n", g.c_str());
      return 2;
    }
    std::printf("# group %s done in %.1f s (total %.1f s)\n", g.c_str(), seconds_since(g0),
                seconds_since(start));
    std::fflush(stdout);
  }
  return 0;
}
