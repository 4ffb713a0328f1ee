// dlm_arrivals: qP, qS1 and qS2 travel times in the Igel (1995) triclinic
// medium on the lattice, against the Christoffel group-velocity surface, in
// many directions (issue #5).
//   dlm_arrivals [--ppw 16] [--vref 2000] [--wavelengths 5] [--vcut 1800]
//                [--directions 200] [--runs 3] [--scalar double] [--csv FILE]
//                [--traces FILE] [--full-traces FILE] [--isotropic VP,VS]
// A point force with a Ricker wavelet at a site of a periodic box (nothing
// reflects; the box is the smallest in which no periodic image of the source
// reaches a receiver before the last window an arrival >= vcut fast is picked
// in). Receivers on sites at R = wavelengths * vref / f0 along the 26 cube
// directions and a Fibonacci set. Three runs (force along x, y, z) give the
// Green's tensor, from which each wave's response to a force along its own
// polarisation e is projected on e and picked by cross-correlation with the
// wavelet turned like its far-field pulse. Each pick is set against R / |v_g|,
// against the same pick of the exact continuum response (PlaneWaveGreen) and
// against the delay the lattice's dispersion predicts (the same picker on the
// far-field model with D(k)'s phase velocities). The picker is first checked
// on the exact isotropic Stokes solution at the same receivers and sampling.
// A direction is accepted for a sheet when one phase direction radiates along
// it (no cusp), it is not near-singular, the other far-field waves do not
// bias the pick, no image arrives in the window, and both the exact continuum
// and the lattice trace match their far-field models there (correlation >=
// 0.98). Cusp directions are also checked on their earliest branch, reported
// apart. --isotropic runs the same study in an isotropic medium.
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/verify/group_velocity.hpp"
#include "dlm/verify/reference.hpp"
#include "dlm/verify/verify.hpp"

#include <Kokkos_Core.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

using namespace dlm;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::vector<Vec3> ray_directions(int fibonacci) {
  std::vector<Vec3> dirs;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        if (i || j || k)
          dirs.push_back(Vec3(i, j, k).normalized());
  for (const Vec3 &d : sphere_directions(fibonacci))
    dirs.push_back(d);
  return dirs;
}

} // namespace

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  double ppw = 16, vref = 2000, wavelengths = 5, vcut = 1800;
  int fib = 200, runs = 3;
  std::string scalar = "double", csv, traces_csv, full_csv, iso;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--ppw")
      ppw = std::stod(argv[++i]);
    else if (k == "--vref")
      vref = std::stod(argv[++i]);
    else if (k == "--wavelengths")
      wavelengths = std::stod(argv[++i]);
    else if (k == "--vcut")
      vcut = std::stod(argv[++i]);
    else if (k == "--directions")
      fib = std::stoi(argv[++i]);
    else if (k == "--runs")
      runs = std::stoi(argv[++i]);
    else if (k == "--scalar")
      scalar = argv[++i];
    else if (k == "--csv")
      csv = argv[++i];
    else if (k == "--isotropic") // "VP,VS": the same study where Stokes is exact
      iso = argv[++i];
    else if (k == "--full-traces")
      full_csv = argv[++i];
    else if (k == "--traces")
      traces_csv = argv[++i];
  }
  const auto t_all = Clock::now();
  const Medium med = iso.empty() ? igel1995(3000, 2400, VoigtOrder::Standard)
                                 : isotropic(std::stod(iso.substr(0, iso.find(','))),
                                             std::stod(iso.substr(iso.find(',') + 1)), 2400);
  const double a = 10.0, f0 = vref / (ppw * a), t0 = 1.2 / f0;
  const double R = wavelengths * vref / f0;
  const StiffnessInversion inv(a);
  const auto cert = certify(med, inv, inv.solve(med));
  require_stable(cert);
  const double dt = 0.5 * cert.dt_max;
  // The lattice's waves are no faster than the continuum's; 2 % margin.
  const double v_max = 1.02 * max_qp_velocity(med);
  // Isotropic qS is degenerate everywhere: any e normal to d is a polarisation.
  RayOptions ray_opt;
  if (!iso.empty())
    ray_opt.singular_gap = -1;
  const RaySolver rays(med, ray_opt);
  const LatticeDispersion lattice(med, a, dt);
  // The exact continuum response (plane-wave sum) at the same receivers.
  const PlaneWaveGreen exact(med, 1000000);

  ArrivalOptions opt;
  opt.f0 = f0;
  opt.t0 = t0;
  opt.dt = dt;
  opt.v_max = v_max;
  // Cusps are judged on their earliest branch too; the strict verdict (any
  // cusp excluded) is derived below.
  opt.isolated_branches = true;
  opt.min_excitation = runs == 3 ? 0.0 : 0.3;
  const double hw = 0.3 / f0;
  const auto dirs = ray_directions(fib);
  std::vector<std::array<int, 3>> offs;
  for (const Vec3 &d : dirs)
    offs.push_back(receiver_offset(d, R / a));
  // Smallest box in which every arrival at least vcut fast is picked before
  // an image arrives: the window ends 3 % late to cover the lattice's delay.
  const double t_need = 1.03 * R / vcut + t0 + hw + 1.0 / f0;
  int n = 2 * int(std::ceil(R / a));
  for (;; n += 2) {
    bool clear = true;
    for (const auto &o : offs)
      clear = clear &&
              image_arrival(a * Vec3(o[0], o[1], o[2]), {n * a, n * a, n * a}, v_max) >= t_need;
    if (clear)
      break;
  }
  opt.box = {n * a, n * a, n * a};
  const int samples = int(std::ceil((t_need + 0.5 / f0) / dt)) + 1;
  std::printf("%s: phase velocities qS2 >= %.0f, qP <= %.0f m/s; f0 %.3f Hz, "
              "a %.1f m (%.1f points per %.0f m/s wavelength), R %.1f m = %.1f wavelengths, box "
              "%d^3 points (%.1f M sites), dt %.4g s (0.5 dt_max), %d samples, %zu directions\n",
              med.label.c_str(), rays.min_velocity(), rays.max_velocity(), f0, a, ppw, vref, R,
              wavelengths, n, n * double(n) * n / 2e6, dt, samples, dirs.size());
  std::fflush(stdout);

  // --- the picker on the exact isotropic solution (Stokes) ----------------
  {
    // The fastest qP and qS speeds picked here: the fewest wavelengths.
    const double vp = 4400, vs = 2250;
    std::vector<Vec3> xs;
    for (const auto &o : offs)
      xs.push_back(a * Vec3(o[0], o[1], o[2]));
    const auto t_st = Clock::now();
    const StokesPickErrors st = stokes_pick_errors(vp, vs, 2400, xs, f0, t0, dt, hw);
    double worst[2] = {0, 0};
    for (int w = 0; w < 2; ++w)
      for (double e : w == 0 ? st.p : st.s)
        worst[w] = std::max(worst[w], std::isfinite(e) ? std::abs(e) : INFINITY);
    std::printf("picker on Stokes (vp %.0f, vs %.0f, same receivers, f0, dt): max |error| P "
                "%.4f %%, S %.4f %% over %zu receivers (%.1f s)\n",
                vp, vs, 100 * worst[0], 100 * worst[1], xs.size(), seconds_since(t_st));
    std::fflush(stdout);
  }

  // --- predictions ---------------------------------------------------------
  auto t_pred = Clock::now();
  std::vector<std::array<SheetPrediction, 3>> pred;
  for (const auto &o : offs)
    pred.push_back(predict_arrivals(rays, lattice, a * Vec3(o[0], o[1], o[2]),
                                    runs == 3 ? Vec3::Zero() : Vec3(1, 1, 1).normalized(), opt));
  std::printf("predictions: %.1f s\n", seconds_since(t_pred));
  std::fflush(stdout);

  // --- lattice runs --------------------------------------------------------
  const double F = 1e10;
  std::vector<std::vector<std::vector<double>>> G; // [force axis][3 r + c][s]
  double run_wall = 0;
  for (int c = 0; c < runs; ++c) {
    const Vec3 f = F * (runs == 3 ? Vec3(Vec3::Unit(c)) : Vec3(Vec3(1, 1, 1).normalized()));
    const auto t_run = Clock::now();
    G.push_back(scalar == "float"
                    ? lattice_traces<float>(med, a, n, dt, f0, t0, f, offs, samples)
                    : lattice_traces<double>(med, a, n, dt, f0, t0, f, offs, samples));
    const double w = seconds_since(t_run);
    run_wall += w;
    std::printf("run %d/%d: %.1f s\n", c + 1, runs, w);
    std::fflush(stdout);
  }

  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "direction,dx,dy,dz,R_m,sheet,solutions,gap,quarter_turns,vg,t_continuum,t_lattice,"
           "t_measured,error_measured,error_lattice,t_exact,error_exact,interference,"
           "correlation,amplitude,exact_correlation,excluded,earliest_branch\n";
  }
  if (!full_csv.empty()) {
    std::ofstream fo(full_csv);
    fo << "run,receiver,component,sample,u\n";
    for (int c = 0; c < runs; ++c)
      for (std::size_t r = 0; r < offs.size(); ++r)
        for (int i = 0; i < 3; ++i)
          for (int q = 0; q < samples; ++q)
            fo << c << "," << r << "," << i << "," << q << "," << G[c][3 * r + i][q] / F << "\n";
  }
  std::ofstream tr;
  if (!traces_csv.empty()) {
    tr.open(traces_csv);
    tr << "direction,sheet,accepted,t,measured,model_continuum,model_lattice\n";
  }
  struct Tally {
    int accepted = 0;
    double worst = 0, worst_exact = 0, worst_residual = 0;
    std::map<std::string, int> reasons;
  };
  Tally strict[3], branch[3];
  auto tally = [](Tally &t, const std::string &why, double em, double ex, double ev) {
    if (why.empty()) {
      ++t.accepted;
      t.worst = std::max(t.worst, std::abs(em));
      t.worst_exact = std::max(t.worst_exact, std::abs(ex));
      t.worst_residual = std::max(t.worst_residual, std::abs(ev));
    } else {
      ++t.reasons[why.substr(0, why.find(':'))];
    }
  };
  for (std::size_t r = 0; r < offs.size(); ++r) {
    const Vec3 x = a * Vec3(offs[r][0], offs[r][1], offs[r][2]);
    for (int s = 0; s < 3; ++s) {
      const SheetPrediction &p = pred[r][s];
      ArrivalMeasurement meas;
      meas.excluded = p.excluded;
      if (!p.rays.arrivals.empty()) {
        // projection . u for a force along p.force: from the Green's tensor
        // (three runs) or the single run's own force.
        std::vector<double> trace(samples, 0.0);
        for (int i = 0; i < 3; ++i)
          for (int c = 0; c < runs; ++c) {
            const double w = p.projection[i] * (runs == 3 ? p.force[c] : 1.0);
            for (int q = 0; q < samples; ++q)
              trace[q] += w * G[c][3 * r + i][q] / F;
          }
        meas = measure_arrival(trace, p, opt, &exact);
        if (tr)
          for (std::size_t q = 0; q < p.model_lattice.size(); ++q) {
            const int sm = p.model_first + int(q);
            if (sm < samples)
              tr << r << "," << sheet_name(s) << "," << meas.excluded.empty() << "," << sm * dt
                 << "," << trace[sm] << "," << p.model_continuum[q] << "," << p.model_lattice[q]
                 << "\n";
          }
      }
      const double tm = meas.t_measured;
      const double em = tm / p.t_continuum - 1, el = p.t_lattice / p.t_continuum - 1;
      // Exact continuum pick against R/|v_g| (finite-frequency bias), and what
      // neither it nor the lattice's dispersion explains.
      const double ex = meas.t_exact / p.t_continuum - 1;
      const double ev = em - el - ex;
      const std::size_t nsol = p.rays.arrivals.size();
      // Strict: any cusp is excluded; the earliest branch is checked apart.
      const std::string why =
          nsol > 1 ? "cusp: " + std::to_string(nsol) + " phase directions radiate along d"
                   : meas.excluded;
      const std::string early =
          nsol > 1 ? (meas.excluded.empty() ? "accepted" : meas.excluded) : "";
      tally(strict[s], why, em, ex, ev);
      if (nsol > 1)
        tally(branch[s], meas.excluded, em, ex, ev);
      if (out) {
        const Vec3 d = x.normalized();
        out << r << "," << d[0] << "," << d[1] << "," << d[2] << "," << x.norm() << ","
            << sheet_name(s) << "," << nsol << "," << p.rays.min_gap << "," << p.quarter_turns
            << "," << (nsol == 0 ? NAN : 1.0 / p.rays.arrivals[0].slowness) << "," << p.t_continuum
            << "," << p.t_lattice << "," << tm << "," << em << "," << el << "," << meas.t_exact
            << "," << ex << "," << p.interference << "," << meas.match.correlation << ","
            << meas.match.amplitude << "," << meas.exact_match.correlation << ",\"" << why
            << "\",\"" << early << "\"\n";
      }
    }
  }
  auto reasons = [](const Tally &t) {
    std::string o;
    for (const auto &[k, v] : t.reasons)
      o += (o.empty() ? "" : ", ") + k + " " + std::to_string(v);
    return o;
  };
  for (int s = 0; s < 3; ++s) {
    std::printf("%s: %d of %zu directions accepted; max |travel-time error| against R/|v_g| "
                "%.3f %% (exact continuum %.3f %%; measured - exact - lattice dispersion %.3f %%); "
                "excluded: %s\n",
                sheet_name(s), strict[s].accepted, offs.size(), 100 * strict[s].worst,
                100 * strict[s].worst_exact, 100 * strict[s].worst_residual,
                reasons(strict[s]).c_str());
    const int cusps = branch[s].accepted +
                      std::accumulate(branch[s].reasons.begin(), branch[s].reasons.end(), 0,
                                      [](int acc, const auto &kv) { return acc + kv.second; });
    std::printf("    earliest branch of the %d cusp directions: %d accepted, max |error| %.3f %% "
                "(exact continuum %.3f %%; residual %.3f %%)\n",
                cusps, branch[s].accepted, 100 * branch[s].worst, 100 * branch[s].worst_exact,
                100 * branch[s].worst_residual);
  }
  std::printf("lattice runs %.1f s, total %.1f s\n", run_wall, seconds_since(t_all));
  return 0;
}
