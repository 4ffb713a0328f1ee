#include "dlm/lattice/certificate.hpp"
#include "dlm/run/cli.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <ostream>

namespace dlm {

void add_medium_options(CLI::App &app, MediumOptions &opt) {
  auto *g = app.add_option_group("medium", "exactly one medium");
  g->add_option("--iso", opt.iso, "isotropic VP,VS,RHO (m/s, m/s, kg/m^3)")
      ->delimiter(',')
      ->expected(3);
  g->add_option("--vti", opt.vti, "Thomsen VP0,VS0,RHO,EPS,DELTA,GAMMA[,TILT_DEG]")
      ->delimiter(',')
      ->expected(6, 7);
  g->add_option("--tensor", opt.tensor, "named tensor: igel1995 (needs --vp, --rho)")
      ->check(CLI::IsMember({"igel1995"}));
  g->add_option("--voigt", opt.voigt_file, "6x6 text file in Pa (needs --rho)");
  g->require_option(1);
  app.add_option("--vp", opt.vp, "P velocity for --tensor: C33 = rho vp^2 (m/s)");
  app.add_option("--rho", opt.rho, "density for --tensor / --voigt (kg/m^3)");
  app.add_option("--order", opt.order,
                 "order of a 6x6 input: voigt (xx,yy,zz,yz,xz,xy) or "
                 "paper (xx,yy,zz,xy,xz,yz)")
      ->check(CLI::IsMember({"voigt", "paper"}))
      ->capture_default_str();
  app.add_option("--spacing", opt.spacing, "lattice spacing a (m)")->capture_default_str();
  app.add_option("--ppw", opt.ppw, "points per wavelength for the phase-error table")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--grid", opt.grid, "Brillouin-zone scan points per axis")
      ->check(CLI::Range(4, 128))
      ->capture_default_str();
  app.add_flag("--json", opt.json, "print one JSON object");
}

namespace {

Medium medium_from(const MediumOptions &opt) {
  const VoigtOrder order = parse_voigt_order(opt.order);
  if (!opt.iso.empty())
    return isotropic(opt.iso[0], opt.iso[1], opt.iso[2]);
  if (!opt.vti.empty())
    return vti_thomsen(opt.vti[0], opt.vti[1], opt.vti[2], opt.vti[3], opt.vti[4], opt.vti[5],
                       opt.vti.size() > 6 ? opt.vti[6] : 0.0);
  if (!opt.tensor.empty()) {
    if (!(opt.vp > 0))
      throw InputError(fmt::format("--vp: {} m/s; allowed: > 0 (required with --tensor)", opt.vp));
    if (!(opt.rho > 0))
      throw InputError(
          fmt::format("--rho: {} kg/m^3; allowed: > 0 (required with --tensor)", opt.rho));
    return igel1995(opt.vp, opt.rho, order);
  }
  if (!(opt.rho > 0))
    throw InputError(
        fmt::format("--rho: {} kg/m^3; allowed: > 0 (required with --voigt)", opt.rho));
  return from_voigt_file(opt.voigt_file, opt.rho, order);
}

std::string json_vec(const Vec3 &v) {
  return fmt::format("[{:.9g}, {:.9g}, {:.9g}]", v[0], v[1], v[2]);
}

} // namespace

int run_medium(const MediumOptions &opt, std::ostream &out) {
  if (!(opt.spacing > 0) || !std::isfinite(opt.spacing))
    throw InputError(fmt::format("--spacing: {} m; allowed: finite and > 0", opt.spacing));
  for (double p : opt.ppw)
    if (!(p >= 2))
      throw InputError(fmt::format("--ppw: {}; allowed: >= 2 points per wavelength", p));
  const Medium m = medium_from(opt);
  validate(m);
  const StiffnessInversion inv(opt.spacing);
  const Coefficients c = inv.solve(m);
  CertificateOptions copt;
  copt.grid = opt.grid;
  const Certificate cert = certify(m, inv, c, copt);
  std::vector<PhaseError> pes;
  if (cert.stable)
    for (double p : opt.ppw)
      pes.push_back(phase_error(m, inv, c, p));

  const auto &names = coefficient_names();
  static const char *wave[3] = {"qS2", "qS1", "qP"};
  if (opt.json) {
    std::string s = "{\n";
    s += fmt::format("  \"medium\": \"{}\",\n  \"spacing_m\": {:.9g},\n", m.label, opt.spacing);
    s += fmt::format("  \"stable\": {},\n  \"min_eig_ratio\": {:.9g},\n", cert.stable,
                     cert.min_eig_ratio);
    s += fmt::format("  \"k_at_min_per_m\": {},\n", json_vec(cert.k_at_min));
    s += fmt::format("  \"growth_rate_per_s\": {:.9g},\n", cert.growth_rate);
    s += fmt::format("  \"dt_max_s\": {:.9g},\n  \"courant\": {:.9g},\n  \"vp_max\": {:.9g},\n",
                     cert.dt_max, cert.courant, cert.vp_max);
    s += fmt::format("  \"condition_number\": {:.9g},\n", inv.condition_number());
    s += fmt::format("  \"verdict\": \"{}\",\n  \"coefficients\": {{", cert.verdict);
    for (int g = 0; g < kCoefficientCount; ++g)
      s += fmt::format("{}\n    \"{}\": {:.12g}", g ? "," : "", names[g], c[g]);
    s += "\n  },\n  \"phase_error\": {";
    for (size_t i = 0; i < pes.size(); ++i) {
      s += fmt::format("{}\n    \"{}\": {{", i ? "," : "", pes[i].ppw);
      for (int w = 2; w >= 0; --w)
        s += fmt::format("\"{}\": {{\"max\": {:.6g}, \"mean\": {:.6g}}}{}", wave[w],
                         pes[i].max_abs[w], pes[i].mean[w], w ? ", " : "");
      s += "}";
    }
    s += "\n  }\n}\n";
    out << s;
  } else {
    out << fmt::format("medium: {}\nspacing a = {} m, particle mass {:.6g} kg\n", m.label,
                       opt.spacing, cert.mass);
    out << fmt::format("stiffness inversion: rank {}, condition number {:.4g}\n", inv.rank(),
                       inv.condition_number());
    out << "coefficients (k in N/m, b in J; * = negative):\n";
    for (int g = 0; g < kCoefficientCount; ++g)
      out << fmt::format("  {:<22} {:>14.6e} {}\n", names[g], c[g], c[g] < 0 ? "*" : "");
    out << fmt::format("certificate ({} wavevectors): {}\n", cert.scan_points, cert.verdict);
    if (cert.stable) {
      out << fmt::format("dt_max = {:.6g} s, fastest qP {:.6g} m/s, Courant number {:.4f}\n",
                         cert.dt_max, cert.vp_max, cert.courant);
      out << "phase-velocity error vs Christoffel (max |err| signed / mean), semi-discrete:\n";
      out << fmt::format("  {:>5} {:>18} {:>18} {:>18}\n", "ppw", "qP", "qS1", "qS2");
      for (const auto &pe : pes)
        out << fmt::format("  {:>5} {:>8.3f}%/{:>7.3f}% {:>8.3f}%/{:>7.3f}% {:>8.3f}%/{:>7.3f}%\n",
                           pe.ppw, 100 * pe.max_abs[2], 100 * pe.mean[2], 100 * pe.max_abs[1],
                           100 * pe.mean[1], 100 * pe.max_abs[0], 100 * pe.mean[0]);
    }
  }
  return cert.stable ? 0 : 1;
}

} // namespace dlm
