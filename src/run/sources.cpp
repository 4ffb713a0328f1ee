#include "dlm/run/sources.hpp"

#include "dlm/lattice/stiffness.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/parallel/ranks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <optional>
#include <string>

namespace dlm {

Sources::Sources(const Scene &scene, const RankBox &box) : scene_(scene) {
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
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
    main_.push_back(forces.empty() ? std::array<int, 3>{0, 0, 0} : forces[big].site);
    // Each site's force is injected by the rank that owns the site.
    std::vector<SiteForce> mine;
    for (const auto &f : forces)
      if (box.owns(f.site))
        mine.push_back({box.local(f.site), f.f});
    mine_.push_back(std::move(mine));
    end_ = std::max(end_, src.wavelet == SourceSpec::Wavelet::Ricker
                              ? src.t0.value_or(1.2 / src.f0) + 1.5 / src.f0
                              : (src.file_t.empty() ? 0.0 : src.file_t.back()));
  }
}

std::vector<double> Sources::amplitudes(double t) const {
  std::vector<double> amp;
  for (const auto &src : scene_.sources)
    amp.push_back(src.wavelet == SourceSpec::Wavelet::Ricker
                      ? ricker(t, src.f0, src.t0.value_or(1.2 / src.f0))
                      : sampled(t, src.file_t, src.file_v));
  return amp;
}

namespace {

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

} // namespace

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

} // namespace dlm
