#include "dlm/plan/accuracy_plan.hpp"
#include "dlm/plan/echo.hpp"

#include "dlm/io/model_file.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/lattice/stiffness.hpp"
#include "dlm/medium/cell_media.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/scene/source.hpp"
#include "dlm/scene/thrust_fold.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>

namespace dlm {

double ricker_band_edge(double fraction) {
  // x^2 exp(1 - x^2) = r  <=>  y - ln y = 1 - ln r with y = x^2 > 1: Newton from above.
  const double c = 1.0 - std::log(fraction);
  double y = c + std::log(c) + 1.0;
  for (int it = 0; it < 60; ++it) {
    const double step = (y - std::log(y) - c) / (1.0 - 1.0 / y);
    y -= step;
    if (std::abs(step) < 1e-15 * y)
      break;
  }
  return std::sqrt(y);
}

double ricker_shift_misfit(double f0, double tau) {
  const double u = std::pow(M_PI * f0 * tau, 2);
  const double rho = (1.0 - 2.0 * u + u * u / 3.0) * std::exp(-0.5 * u);
  return std::sqrt(std::max(0.0, 2.0 * (1.0 - rho)));
}

SourceBand source_band(const SourceSpec &src, double fraction) {
  SourceBand b;
  b.fraction = fraction;
  const int n = 400;
  if (src.wavelet == SourceSpec::Wavelet::Ricker) {
    // |W(f)| ~ (f/f0)^2 exp(-(f/f0)^2); its power is below 1e-12 of the peak past 4.5 f0.
    b.wavelet = "ricker";
    b.f_peak = src.f0;
    b.f_max = ricker_band_edge(fraction) * src.f0;
    for (int i = 0; i < n; ++i) {
      const double x = 4.5 * (i + 0.5) / n;
      b.omega.push_back(2 * M_PI * x * src.f0);
      b.power.push_back(std::pow(x * x * std::exp(-x * x), 2));
    }
    return b;
  }
  // A file wavelet as the run sees it (piecewise linear), resampled uniformly
  // at its finest step (at most 2^16 samples), and its spectrum by direct DFT.
  b.wavelet = "file";
  const auto &ts = src.file_t;
  double h = INFINITY;
  for (std::size_t i = 1; i < ts.size(); ++i)
    h = std::min(h, ts[i] - ts[i - 1]);
  const double span = ts.back() - ts.front();
  h = std::max(h, span / 65536.0);
  const int ns = int(std::floor(span / h)) + 1;
  std::vector<double> w(ns);
  for (int s = 0; s < ns; ++s)
    w[s] = sampled(ts.front() + s * h, ts, src.file_v);
  const double f_nyquist = 0.5 / h;
  std::vector<double> amp(n);
  for (int i = 0; i < n; ++i) {
    const double f = f_nyquist * (i + 0.5) / n;
    std::complex<double> sum = 0, rot = std::polar(1.0, -2 * M_PI * f * h), z = 1;
    for (int s = 0; s < ns; ++s, z *= rot)
      sum += w[s] * z;
    amp[i] = std::abs(sum) * h;
    b.omega.push_back(2 * M_PI * f);
    b.power.push_back(amp[i] * amp[i]);
  }
  const int ip = int(std::max_element(amp.begin(), amp.end()) - amp.begin());
  b.f_peak = b.omega[ip] / (2 * M_PI);
  b.f_max = b.f_peak;
  for (int i = n - 1; i >= ip; --i)
    if (amp[i] >= fraction * amp[ip]) {
      b.f_max = b.omega[i] / (2 * M_PI);
      break;
    }
  return b;
}

double spectral_misfit(const std::vector<double> &power, const std::vector<double> &phase) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < power.size(); ++i) {
    den += power[i];
    // |exp(i phi) - 1|^2 = 2 - 2 cos phi; a frequency the lattice cannot carry is missed (1).
    num += power[i] * (std::isnan(phase[i]) ? 1.0 : 2.0 - 2.0 * std::cos(phase[i]));
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

DirectionalDispersion::DirectionalDispersion(const Medium &m, const Vec3 &n_in, int samples)
    : n_(n_in.normalized()) {
  // Spacing 1 m: the errors are functions of k a alone.
  const StiffnessInversion inv(1.0);
  const Stencil st = build_stencil(inv.springs(), inv.solve(m));
  const double mass = m.rho * inv.springs().volume_per_particle();
  Eigen::SelfAdjointEigenSolver<Mat3> chr(christoffel(m.C, n_) / m.rho);
  for (int q = 0; q < 3; ++q) {
    v_[q] = std::sqrt(std::max(0.0, chr.eigenvalues()[q]));
    e_[q] = chr.eigenvectors().col(q);
    x_[q] = {0.0};
    err_[q] = {0.0};
  }
  // Up to the zone's farthest face along n (X at pi / a); each sheet's table
  // ends where its frequency stops rising (group velocity 0). Sheets are
  // followed by their polarisation, not by the order of the eigenvalues:
  // branches cross (the two S waves of an isotropic medium along [110]).
  std::array<bool, 3> open{true, true, true};
  Mat3 prev = Mat3::Identity();
  for (int i = 1; i <= samples; ++i) {
    const double kappa = M_PI * i / samples;
    // D(k) is real: its sine terms cancel pairwise (centrosymmetry).
    Eigen::SelfAdjointEigenSolver<Mat3> eig(Mat3(dynamical_matrix(st, 1.0, kappa * n_).real()));
    std::array<int, 3> perm{0, 1, 2}, best = perm;
    if (i > 1) {
      double best_overlap = -1;
      do {
        double o = 0;
        for (int q = 0; q < 3; ++q)
          o += std::abs(prev.col(q).dot(eig.eigenvectors().col(perm[q])));
        if (o > best_overlap)
          best_overlap = o, best = perm;
      } while (std::next_permutation(perm.begin(), perm.end()));
    }
    for (int q = 0; q < 3; ++q) {
      prev.col(q) = eig.eigenvectors().col(best[q]);
      if (i <= samples / 6) // up to k a = pi / 6: the polarisation the sources radiate
        lattice_e_[q] = prev.col(q);
      if (!open[q])
        continue;
      const double lam = eig.eigenvalues()[best[q]];
      const double x = std::sqrt(std::max(0.0, lam / mass)) / v_[q];
      if (!(x > x_[q].back())) {
        open[q] = false;
        continue;
      }
      x_[q].push_back(x);
      err_[q].push_back(x / kappa - 1.0);
    }
  }
}

double DirectionalDispersion::phase_error(int q, double x) const {
  const auto &xs = x_[q];
  if (!(x >= 0) || x > xs.back())
    return NAN;
  const std::size_t i = std::min<std::size_t>(
      xs.size() - 2, std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1);
  const double t = (x - xs[i]) / (xs[i + 1] - xs[i]);
  return err_[q][i] + t * (err_[q][i + 1] - err_[q][i]);
}

double DirectionalDispersion::group_error(int q, double x) const {
  const auto &xs = x_[q];
  if (!(x >= 0) || x > xs.back() || xs.size() < 3)
    return NAN;
  // kappa = x / (1 + err) at the nodes; d x / d kappa - 1 by differences, interpolated.
  auto kappa = [&](std::size_t i) { return i == 0 ? 0.0 : xs[i] / (1.0 + err_[q][i]); };
  auto slope = [&](std::size_t i) {
    const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(xs.size() - 1, i + 1);
    return (xs[hi] - xs[lo]) / (kappa(hi) - kappa(lo)) - 1.0;
  };
  const std::size_t i = std::min<std::size_t>(
      xs.size() - 2, std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1);
  const double t = (x - xs[i]) / (xs[i + 1] - xs[i]);
  return slope(i) + t * (slope(i + 1) - slope(i));
}

double verlet_phase_error(double f, double dt) {
  const double y = M_PI * f * dt; // omega dt / 2
  if (y >= 0.5 * M_PI)
    return NAN;
  return y < 1e-8 ? y * y / 6.0 : y / std::sin(y) - 1.0;
}

const char *wave_name(int sheet) {
  static const char *names[3] = {"qS2", "qS1", "qP"};
  return names[std::clamp(sheet, 0, 2)];
}

SlowestWave slowest_wave(const Medium &m) {
  SlowestWave best;
  best.velocity = INFINITY;
  for (const Vec3 &d : sphere_directions(4000)) {
    const double v = christoffel_velocities(m, d)[0];
    if (v < best.velocity)
      best.velocity = v, best.direction = d;
  }
  // Pattern search on the sphere about the best sample.
  for (double step = 0.05; step > 1e-7; step *= 0.5) {
    bool moved = true;
    while (moved) {
      moved = false;
      const Vec3 d = best.direction;
      const Vec3 u = d.unitOrthogonal(), w = d.cross(u);
      for (const Vec3 &t : {u, Vec3(-u), w, Vec3(-w)}) {
        const Vec3 c = (d + step * t).normalized();
        const double v = christoffel_velocities(m, c)[0];
        if (v < best.velocity)
          best.velocity = v, best.direction = c, moved = true;
      }
    }
  }
  return best;
}

// ---------------------------------------------------------------- media

struct PlanMedia::ModelSampler {
  GridModel file;
  bool generated = false;
  std::array<double, 3> origin{0, 0, 0}, extent{0, 0, 0};
  std::array<double, 2> vp_range{0, 0};
  bool isotropic = false;
  // vp and vs (isotropic mode) at x, as build_scene_medium samples them.
  std::array<double, 2> at(const Vec3 &x) const {
    if (generated) {
      const double vp =
          thrust_fold_vp(x[0] - origin[0], x[1] - origin[1], x[2] - origin[2], extent, vp_range);
      return {vp, vp / std::sqrt(3.0)};
    }
    const std::array<double, 3> p{x[0], x[1], x[2]};
    return {file.at("vp", p), isotropic ? file.at("vs", p) : 0.0};
  }
};

namespace {

// The fastest qP velocity of a medium over directions (m/s).
double fastest_p(const Medium &m) {
  static const std::vector<Vec3> dirs = sphere_directions(400);
  double v = 0;
  for (const Vec3 &n : dirs)
    v = std::max(v, christoffel_velocities(m, n)[2]);
  return v;
}

} // namespace

PlanMedia::PlanMedia(const Scene &scene, const StabilityLimit &limit) : scene_(scene) {
  init();
  limit_per_m_ = limit.dt > 0 ? limit.dt / scene.grid.spacing : dt_max_per_m_;
  assembled_limit_ = limit.dt > 0 && limit.assembled;
}

void PlanMedia::init() {
  const Scene &scene = scene_;
  const StiffnessInversion inv(1.0);
  auto dt_max_per_m = [&](const Medium &m, const std::string &field) {
    validate(m, field);
    const Certificate cert = certify(m, inv, inv.solve(m));
    require_stable(cert, field);
    return cert.dt_max;
  };
  if (!scene.model) {
    dt_max_per_m_ = INFINITY;
    for (std::size_t q = 0; q < scene.regions.size(); ++q) {
      const std::string field = "medium[" + std::to_string(q) + "]";
      media_.push_back(scene.regions[q].medium);
      names_.push_back(scene.regions[q].name.empty() ? field : scene.regions[q].name);
      sigma_min_.push_back(1.0);
      region_medium_.push_back(int(q));
      dt_max_per_m_ = std::min(dt_max_per_m_, dt_max_per_m(scene.regions[q].medium, field));
      vp_max_ = std::max(vp_max_, fastest_p(scene.regions[q].medium));
    }
    return;
  }
  const ModelSpec &ms = *scene.model;
  auto sampler = std::make_shared<ModelSampler>();
  sampler->generated = !ms.generate.empty();
  sampler->origin = scene.grid.origin;
  sampler->extent = {scene.grid.extent(0), scene.grid.extent(1), scene.grid.extent(2)};
  sampler->vp_range = ms.vp_range;
  sampler->isotropic = ms.mode == "isotropic";
  if (ms.mode == "thomsen" || ms.mode == "cij") {
    // Per-cell anisotropy, planned as the slowest model point's medium
    // scaled by sqrt(C33 / rho) point by point: an approximation (the
    // anisotropy's variation is not followed along the path).
    const CellModel cm = read_cell_model(ms, inv);
    sampler->file.n = cm.grid.n;
    sampler->file.origin = cm.grid.origin;
    sampler->file.spacing = cm.grid.spacing;
    sampler->file.fields["vp"] = cm.grid.fields.at("vp");
    model_ = sampler;
    const Medium &base = cm.slowest;
    vp_base_ = std::sqrt(base.C(2, 2) / base.rho);
    media_.push_back(base);
    names_.push_back("model (" + ms.mode + " per cell; planned as its slowest point, scaled)");
    const auto &vp = cm.grid.fields.at("vp");
    sigma_min_.push_back(*std::min_element(vp.begin(), vp.end()) / vp_base_);
    dt_max_per_m_ = cm.dt_max; // the inversion is at a = 1 m
    vp_max_ = *std::max_element(vp.begin(), vp.end()) * fastest_p(base) / vp_base_;
    return;
  }
  if (!sampler->generated)
    sampler->file =
        read_scene_model(ms, sampler->isotropic ? std::vector<std::string>{"vp", "vs", "rho"}
                                                : std::vector<std::string>{"vp", "rho"});
  model_ = sampler;
  // The slowest and fastest sites, on the grid points at a stride of at most 64 per axis.
  double vp_max = 0, vs_min = INFINITY, ratio_at_min = 1, vp_min = INFINITY;
  const GridSpec &g = scene.grid;
  std::array<int, 3> stride;
  for (int ax = 0; ax < 3; ++ax)
    stride[ax] = std::max(1, (g.points[ax] + 63) / 64);
  for (int i = 0; i < g.points[0]; i += stride[0])
    for (int j = 0; j < g.points[1]; j += stride[1])
      for (int k = 0; k < g.points[2]; k += stride[2]) {
        const Vec3 x(g.origin[0] + i * g.spacing, g.origin[1] + j * g.spacing,
                     g.origin[2] + k * g.spacing);
        const auto v = sampler->at(x);
        vp_max = std::max(vp_max, v[0]);
        vp_min = std::min(vp_min, v[0]);
        if (sampler->isotropic && v[1] < vs_min)
          vs_min = v[1], ratio_at_min = v[1] / v[0];
      }
  if (!sampler->isotropic) {
    vp_base_ = std::sqrt(ms.base.C(2, 2) / ms.base.rho);
    media_.push_back(ms.base);
    names_.push_back("model (scaled " + ms.base.label + ")");
    sigma_min_.push_back(vp_min / vp_base_);
    dt_max_per_m_ = dt_max_per_m(ms.base, "model.base") * vp_base_ / vp_max;
    vp_max_ = vp_max * fastest_p(ms.base) / vp_base_;
    return;
  }
  // Isotropic media share one Courant limit; the listed medium is the slowest site's.
  const int slow = isotropic_medium(ratio_at_min);
  names_[slow] = "model (isotropic, slowest site)";
  sigma_min_[slow] = vs_min / ratio_at_min;
  dt_max_per_m_ = dt_max_per_m(media_[slow], "model") / vp_max;
  vp_max_ = vp_max;
}

Medium PlanMedia::scaled_medium_at(const Vec3 &x) const {
  double sigma = 1.0;
  Medium m = media_[medium_at(x, &sigma)];
  m.C *= sigma * sigma;
  return m;
}

int PlanMedia::isotropic_medium(double ratio) const {
  // One table medium per vs / vp rounded to 1e-3, at vp = 1 m/s.
  const double r = std::round(ratio * 1000.0) / 1000.0;
  for (std::size_t q = 0; q < media_.size(); ++q)
    if (std::abs(media_[q].C(3, 3) / media_[q].C(0, 0) - r * r) < 1e-12)
      return int(q);
  media_.push_back(isotropic(1.0, r, 1.0));
  names_.push_back("model (isotropic, vs/vp " + std::to_string(r) + ")");
  sigma_min_.push_back(1.0);
  return int(media_.size()) - 1;
}

int PlanMedia::medium_at(const Vec3 &x, double *sigma) const {
  *sigma = 1.0;
  if (!model_) {
    int r = 0;
    const std::array<double, 3> p{x[0], x[1], x[2]};
    for (std::size_t q = 0; q < scene_.regions.size(); ++q)
      if (region_contains(scene_.regions[q], p))
        r = int(q);
    return region_medium_[r];
  }
  const auto v = model_->at(x);
  if (!model_->isotropic) {
    *sigma = v[0] / vp_base_;
    return 0;
  }
  *sigma = v[0];
  return isotropic_medium(v[1] / v[0]);
}

bool PlanMedia::is_isotropic(int medium) const { return dlm::is_isotropic(media_[medium].C, 1e-9); }

const std::vector<Vec3> &PlanMedia::phase_samples() const {
  if (samples_.empty())
    samples_ = sphere_directions(kPhaseSamples);
  return samples_;
}

const Vec3 &PlanMedia::group_direction(int medium, int sample, int sheet) const {
  auto it = group_.find(medium);
  if (it == group_.end()) {
    // v_g = grad_k omega = v n + grad_sphere v, by central differences on the sphere.
    const Medium &m = media_[medium];
    std::vector<std::array<Vec3, 3>> g;
    const double h = 1e-5;
    for (const Vec3 &n : phase_samples()) {
      const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
      const Vec3 v = christoffel_velocities(m, n);
      const Vec3 d1 = (christoffel_velocities(m, (n + h * t1).normalized()) -
                       christoffel_velocities(m, (n - h * t1).normalized())) /
                      (2 * h);
      const Vec3 d2 = (christoffel_velocities(m, (n + h * t2).normalized()) -
                       christoffel_velocities(m, (n - h * t2).normalized())) /
                      (2 * h);
      std::array<Vec3, 3> gs;
      for (int q = 0; q < 3; ++q)
        gs[q] = (v[q] * n + d1[q] * t1 + d2[q] * t2).normalized();
      g.push_back(gs);
    }
    it = group_.emplace(medium, std::move(g)).first;
  }
  return it->second[sample][sheet];
}

const DirectionalDispersion &PlanMedia::sample_table(int medium, int sample) const {
  const auto key = std::make_pair(medium, sample);
  auto it = tables_.find(key);
  if (it == tables_.end())
    it = tables_.emplace(key, DirectionalDispersion(media_[medium], phase_samples()[sample])).first;
  return it->second;
}

std::vector<PlanMedia::Piece> PlanMedia::path(const Vec3 &x, const Vec3 &y) const {
  const double R = (y - x).norm();
  std::vector<Piece> out;
  if (!model_ && media_.size() == 1) {
    out.push_back({0, 1.0, R});
    return out;
  }
  // Midpoints of pieces of at most one spacing (at most 512 of them).
  const int n = std::clamp(int(std::ceil(R / scene_.grid.spacing)), 1, 512);
  for (int s = 0; s < n; ++s) {
    Piece p;
    p.medium = medium_at(x + (y - x) * ((s + 0.5) / n), &p.sigma);
    p.length = R / n;
    if (!out.empty() && out.back().medium == p.medium && out.back().sigma == p.sigma)
      out.back().length += p.length;
    else
      out.push_back(p);
  }
  return out;
}

// ---------------------------------------------------------------- the plan

namespace {

Mat3 moment_matrix(const std::array<double, 6> &m) {
  Mat3 M;
  M << m[0], m[5], m[4], m[5], m[1], m[3], m[4], m[3], m[2];
  return M;
}

// One arrival: its sheet (0 the slowest), its dispersion per piece of the
// path, n.d, and its share of the energy.
struct Arrival {
  int sheet;
  std::vector<const DirectionalDispersion *> tables; // per piece
  double nd = 1.0, weight = 0.0;
};

// The path's pieces, merged: the phase is additive along the path, so pieces
// of one medium and (to 0.5 %) one velocity scale are summed, whatever their
// order.
std::vector<PlanMedia::Piece> merged_pieces(const PlanMedia &media, const Vec3 &xs,
                                            const Vec3 &xr) {
  std::map<std::pair<int, long>, PlanMedia::Piece> merged;
  for (const auto &p : media.path(xs, xr)) {
    auto &m = merged[{p.medium, std::lround(std::log(p.sigma) * 200)}];
    m.medium = p.medium;
    m.sigma = p.sigma;
    m.length += p.length;
  }
  std::vector<PlanMedia::Piece> pieces;
  for (const auto &kv : merged)
    pieces.push_back(kv.second);
  return pieces;
}

// The arrivals of each sheet: isotropic media carry the wave along d with
// phase direction d (the lattice's own polarisations, which split the S
// degeneracy); anisotropic ones every phase sample whose group direction is
// within the cone about d (the nearest if none), each with its energy.
// (along_d holds the isotropic pieces' tables the arrivals point to.)
std::vector<Arrival> sheet_arrivals(const PlanMedia &media,
                                    const std::vector<PlanMedia::Piece> &pieces, int m0,
                                    bool isotropic, bool moment, const Vec3 &d, const Vec3 &F,
                                    const Vec3 &Md, std::map<int, DirectionalDispersion> &along_d) {
  std::vector<Arrival> arrivals;
  if (isotropic) {
    // The source's own medium too: the pieces are sampled at their midpoints,
    // so in a graded model the first piece can lie in another medium.
    along_d.emplace(m0, DirectionalDispersion(media.media()[m0], d));
    for (const auto &p : pieces)
      if (!along_d.count(p.medium))
        along_d.emplace(p.medium, DirectionalDispersion(media.media()[p.medium], d));
    for (int q = 0; q < 3; ++q) {
      Arrival ar;
      ar.sheet = q;
      for (const auto &p : pieces)
        ar.tables.push_back(&along_d.at(p.medium));
      const Vec3 e = along_d.at(m0).lattice_polarisation(q);
      const double proj = e.dot(moment ? Md : F), v = along_d.at(m0).velocity(q);
      ar.weight = proj * proj / std::pow(v, moment ? 6 : 4);
      arrivals.push_back(ar);
    }
  } else {
    const auto &ns = media.phase_samples();
    const double cone = std::cos(PlanMedia::kRayCone);
    for (int q = 0; q < 3; ++q) {
      std::vector<int> hit;
      int best = 0;
      double best_dot = -2;
      for (int i = 0; i < int(ns.size()); ++i) {
        const double c = media.group_direction(m0, i, q).dot(d);
        if (c > cone)
          hit.push_back(i);
        if (c > best_dot)
          best_dot = c, best = i;
      }
      if (hit.empty())
        hit.push_back(best);
      for (int i : hit) {
        Arrival ar;
        ar.sheet = q;
        for (const auto &p : pieces)
          ar.tables.push_back(&media.sample_table(p.medium, i));
        ar.nd = ns[i].dot(d);
        const DirectionalDispersion &t0 = media.sample_table(m0, i);
        const double proj = t0.polarisation(q).dot(moment ? Md : F), v = t0.velocity(q);
        ar.weight = proj * proj / std::pow(v, moment ? 6 : 4);
        arrivals.push_back(ar);
      }
    }
  }
  return arrivals;
}

// Path in slowest wavelengths and points per wavelength, and the arrival
// shift of qS2 at the peak frequency (the first arrival of the sheet).
void path_wavelengths(ReceiverAccuracy &r, const std::vector<Arrival> &arrivals,
                      const std::vector<PlanMedia::Piece> &pieces, const SourceBand &band,
                      double a) {
  r.points_per_wavelength = INFINITY;
  const double wpeak = 2 * M_PI * band.f_peak;
  for (const Arrival &ar : arrivals) {
    if (ar.sheet != 0)
      continue;
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      const double v = pieces[p].sigma * ar.tables[p]->velocity(0);
      r.wavelengths += pieces[p].length * band.f_max / v;
      r.points_per_wavelength = std::min(r.points_per_wavelength, v / (band.f_max * a));
      const double eg = ar.tables[p]->group_error(0, wpeak * a / v);
      r.arrival_shift_s += std::isnan(eg) ? NAN : -pieces[p].length / v * eg / (1.0 + eg);
    }
    break;
  }
}

// phi(omega) of each arrival; its misfit; the sheets' and the total, energy-weighted.
void phase_misfit(ReceiverAccuracy &r, const std::vector<Arrival> &arrivals,
                  const std::vector<PlanMedia::Piece> &pieces, const SourceBand &band,
                  const std::vector<double> &power, double a, double dt, double width) {
  const std::size_t nw = band.omega.size();
  std::array<double, 3> num{0, 0, 0}, den{0, 0, 0};
  std::vector<double> phase(nw), pq(nw);
  for (const Arrival &ar : arrivals) {
    const int q = ar.sheet;
    for (std::size_t i = 0; i < nw; ++i) {
      const double w = band.omega[i];
      const double ve = verlet_phase_error(w / (2 * M_PI), dt);
      // Verlet: the lattice wave of frequency w has Omega = 2/dt sin(w dt / 2) = w / (1 + ve).
      const double weff = w / (1.0 + ve);
      phase[i] = 0;
      for (std::size_t p = 0; p < pieces.size(); ++p) {
        const double v = pieces[p].sigma * ar.tables[p]->velocity(q);
        const double e = ar.tables[p]->phase_error(q, weff * a / v);
        // phi = w L (n.d) (1 / v_lattice - 1 / v), v_lattice = v (1 + e) w / weff.
        phase[i] += w * pieces[p].length * ar.nd / v * (weff / (w * (1.0 + e)) - 1.0);
      }
      pq[i] = power[i];
      if (width > 0)
        pq[i] *=
            std::exp(-std::pow(w * width / (pieces.front().sigma * ar.tables[0]->velocity(q)), 2));
    }
    const double m = spectral_misfit(pq, phase);
    num[q] += ar.weight * m * m;
    den[q] += ar.weight;
  }
  double total_num = 0, total_den = 0;
  for (int q = 0; q < 3; ++q) {
    r.misfit_by_wave[q] = den[q] > 0 ? std::sqrt(num[q] / den[q]) : 0.0;
    total_num += num[q];
    total_den += den[q];
  }
  // A nodal direction of every wave: weigh them equally.
  r.predicted_misfit =
      total_den > 0
          ? std::sqrt(total_num / total_den)
          : std::sqrt((std::pow(r.misfit_by_wave[0], 2) + std::pow(r.misfit_by_wave[1], 2) +
                       std::pow(r.misfit_by_wave[2], 2)) /
                      3);
}

// One source's prediction at one receiver.
ReceiverAccuracy predict(const PlanMedia &media, const SourceSpec &src, const SourceBand &band,
                         const Vec3 &xs, const Vec3 &xr, double a, double dt, double width) {
  ReceiverAccuracy r;
  const Vec3 dx = xr - xs;
  const double R = dx.norm();
  r.distance_m = R;
  if (R < 1e-9 * a)
    return r;
  const Vec3 d = dx / R;
  const std::vector<PlanMedia::Piece> pieces = merged_pieces(media, xs, xr);
  const int m0 = media.path(xs, xs + 1e-9 * a * d).front().medium; // the source's medium
  bool isotropic = true;
  for (const auto &p : pieces)
    isotropic = isotropic && media.is_isotropic(p.medium);
  const bool moment = src.kind == SourceSpec::Kind::MomentTensor;
  // A moment tensor radiates the wavelet's derivative: its power times omega^2.
  std::vector<double> power = band.power;
  if (moment)
    for (std::size_t i = 0; i < power.size(); ++i)
      power[i] *= band.omega[i] * band.omega[i];
  const Vec3 F(src.direction[0], src.direction[1], src.direction[2]);
  const Vec3 Md = moment ? Vec3(moment_matrix(src.moment) * d) : Vec3::Zero();
  std::map<int, DirectionalDispersion> along_d;
  const std::vector<Arrival> arrivals =
      sheet_arrivals(media, pieces, m0, isotropic, moment, d, F, Md, along_d);
  path_wavelengths(r, arrivals, pieces, band, a);
  phase_misfit(r, arrivals, pieces, band, power, a, dt, width);
  return r;
}

Vec3 as_vec(const std::array<double, 3> &x) { return Vec3(x[0], x[1], x[2]); }

void add_echo(ReceiverAccuracy &r, const EchoPrediction &e) {
  r.echo_misfit = e.misfit;
  r.echo_face = e.face;
  r.echo_via_surface = e.via_surface;
  r.echo_sheet = e.sheet;
  r.echo_angle_deg = e.angle_deg;
  r.echo_share = e.share;
  r.predicted_misfit = std::hypot(r.dispersion_misfit, r.echo_misfit);
}

} // namespace

TimeStep plan_time_step(const PlanMedia &media, double a, double target,
                        const std::vector<int> &only, PlanTerms terms) {
  const TimeSpec &t = media.scene().time;
  TimeStep ts;
  ts.limit = media.dt_limit(a);
  ts.target = target;
  ts.assembled_limit = media.assembled_limit();
  auto misfit = [&](double dt) {
    return plan_accuracy(media, a, dt, only, 0.0, terms).predicted_misfit;
  };
  auto take = [&](TimeStep::Rule rule, double dt, double m) {
    ts.rule = rule;
    ts.dt = dt;
    ts.fraction = dt / ts.limit;
    ts.predicted_misfit = m;
    return ts;
  };
  // Overrides. A time.dt above the limit (at a finer spacing than the
  // scene's: the run refuses it at its own) falls back to the rules below.
  if (t.dt && *t.dt <= ts.limit)
    return take(TimeStep::Rule::Given, *t.dt, misfit(*t.dt));
  if (t.dt_fraction)
    return take(TimeStep::Rule::Fraction, *t.dt_fraction * ts.limit,
                misfit(*t.dt_fraction * ts.limit));
  // From the margin down: the first candidate that meets the target is the
  // largest. An unpredictable misfit (NaN) counts as missing the target.
  const int n = int(std::lround((kDtMargin - kDtFractionLowest) / kDtFractionStep));
  std::vector<double> f(n + 1), m(n + 1);
  for (int i = 0; i <= n; ++i) {
    f[i] = kDtMargin - i * kDtFractionStep;
    m[i] = misfit(f[i] * ts.limit);
    if (m[i] <= target)
      return take(TimeStep::Rule::Planned, f[i] * ts.limit, m[i]);
    if (std::isnan(m[i]))
      m[i] = INFINITY;
  }
  const double best = *std::min_element(m.begin(), m.end());
  int i = 0; // the largest candidate as good as the best (all unpredictable: the margin)
  while (i < n && !(m[i] <= best * (1 + kDtMisfitTie)))
    ++i;
  return take(TimeStep::Rule::Closest, f[i] * ts.limit,
              std::isfinite(m[i]) ? m[i] : misfit(f[i] * ts.limit));
}

const char *rule_name(TimeStep::Rule rule) {
  switch (rule) {
  case TimeStep::Rule::Given:
    return "time.dt";
  case TimeStep::Rule::Fraction:
    return "time.dt_fraction";
  case TimeStep::Rule::Planned:
    return "planned";
  case TimeStep::Rule::Closest:
    break;
  }
  return "closest";
}

std::string describe_time_step(const TimeStep &t) {
  const std::string limit = fmt::format(
      "{} ({:.6g} s)",
      t.assembled_limit ? "the assembled operator's limit" : "the certified dt_max", t.limit);
  const std::string head = fmt::format(
      "time step: dt = {:.6g} s, {:.3f} of the stability limit, {}: ", t.dt, t.fraction, limit);
  switch (t.rule) {
  case TimeStep::Rule::Given:
    return head + "time.dt given (an override of the plan)";
  case TimeStep::Rule::Fraction:
    return head + "time.dt_fraction given (an override of the plan)";
  case TimeStep::Rule::Planned:
    return head + fmt::format("planned: the largest of the fractions {:.2f}-{:.2f} whose "
                              "predicted misfit ({:.3g}) meets accuracy.target = {:g}",
                              kDtFractionLowest, kDtMargin, t.predicted_misfit, t.target);
  case TimeStep::Rule::Closest:
    break;
  }
  return head + fmt::format("planned: no fraction in {:.2f}-{:.2f} is predicted to meet "
                            "accuracy.target = {:g}; this one's predicted misfit ({:.3g}) is "
                            "the smallest, or within {:g} % of it at a larger dt",
                            kDtFractionLowest, kDtMargin, t.target, t.predicted_misfit,
                            100 * kDtMisfitTie);
}

AccuracyPlan plan_accuracy(const PlanMedia &media, double a, double dt,
                           const std::vector<int> &only, double width, PlanTerms terms) {
  const Scene &scene = media.scene();
  AccuracyPlan plan;
  plan.spacing = a;
  plan.dt = dt;
  double f_top = 0;
  for (const auto &src : scene.sources) {
    SourceAccuracy s;
    s.band = source_band(src);
    s.samples_per_period = 1.0 / (s.band.f_max * dt);
    s.dt_samples = s.band.f_max * dt < 0.5;
    s.time_step_error = verlet_phase_error(s.band.f_max, dt);
    f_top = std::max(f_top, s.band.f_max);
    plan.sources.push_back(s);
  }
  for (std::size_t q = 0; q < media.media().size(); ++q) {
    MediumAccuracy m;
    m.name = media.names()[q];
    m.slowest = slowest_wave(media.media()[q]);
    const DirectionalDispersion t(media.media()[q], m.slowest.direction);
    m.slowest.velocity *= media.sigma_min()[q];
    m.ppw = m.slowest.velocity / (f_top * a);
    const double x = 2 * M_PI / m.ppw;
    m.phase_error = t.phase_error(0, x);
    m.group_error = t.group_error(0, x);
    plan.media.push_back(m);
  }
  // Receivers; without any, the interior corner farthest from the first source.
  std::vector<ReceiverSpec> recs = scene.receivers;
  if (recs.empty()) {
    plan.receivers_given = false;
    const GridSpec &g = scene.grid;
    const Vec3 xs = as_vec(scene.sources.front().position);
    ReceiverSpec far;
    far.name = "farthest interior corner";
    double best = -1;
    for (int c = 0; c < 8; ++c) {
      std::array<double, 3> x;
      for (int ax = 0; ax < 3; ++ax) {
        const bool hi = c & (1 << ax);
        const int face = 2 * ax + (hi ? 1 : 0);
        const double layer =
            scene.absorbing.faces[face] && !g.periodic[ax] ? scene.absorbing.thickness * a : 0.0;
        x[ax] = hi ? g.origin[ax] + g.extent(ax) - layer : g.origin[ax] + layer;
      }
      const double r = (as_vec(x) - xs).norm();
      if (r > best)
        best = r, far.position = x;
    }
    recs.push_back(far);
  }
  const std::array<FaceLayer, 6> faces = scene_face_layers(scene, media.vp_max());
  std::vector<int> which = only;
  if (which.empty())
    for (int i = 0; i < int(recs.size()); ++i)
      which.push_back(i);
  for (int i : which) {
    ReceiverAccuracy worst;
    worst.predicted_misfit = -1;
    for (std::size_t s = 0; s < scene.sources.size(); ++s) {
      const Vec3 xs = as_vec(scene.sources[s].position), xr = as_vec(recs[i].position);
      ReceiverAccuracy r =
          predict(media, scene.sources[s], plan.sources[s].band, xs, xr, a, dt, width);
      r.dispersion_misfit = r.predicted_misfit;
      if (terms == PlanTerms::All)
        add_echo(r, predict_echo(scene, faces, media.scaled_medium_at(xs), scene.sources[s],
                                 plan.sources[s].band, xs, xr, a));
      if (r.predicted_misfit > worst.predicted_misfit) {
        worst = r;
        worst.source = int(s);
      }
    }
    worst.name = recs[i].name;
    plan.receivers.push_back(worst);
    if (plan.worst < 0 || worst.predicted_misfit > plan.predicted_misfit) {
      plan.worst = int(plan.receivers.size()) - 1;
      plan.predicted_misfit = worst.predicted_misfit;
    }
  }
  return plan;
}

double recommended_spacing(const PlanMedia &media, double target) {
  const double a0 = media.scene().grid.spacing;
  constexpr PlanTerms D = PlanTerms::Dispersion;
  const AccuracyPlan full =
      plan_accuracy(media, a0, plan_time_step(media, a0, target, {}, D).dt, {}, 0.0, D);
  // The search follows the receivers worst at the scene's spacing.
  std::vector<int> order(full.receivers.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = int(i);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return full.receivers[x].predicted_misfit > full.receivers[y].predicted_misfit;
  });
  order.resize(std::min<std::size_t>(order.size(), 4));
  if (!full.receivers_given)
    order.clear();
  auto misfit = [&](double a) {
    return plan_time_step(media, a, target, order, D).predicted_misfit;
  };
  // Bracket [lo, hi] with misfit(lo) <= target < misfit(hi), then bisect in log a.
  double lo = a0, hi = a0;
  if (full.predicted_misfit <= target) {
    for (int it = 0; it < 40 && misfit(hi) <= target; ++it)
      lo = hi, hi *= 1.5;
  } else {
    for (int it = 0; it < 40 && misfit(lo) > target; ++it)
      hi = lo, lo /= 1.5;
  }
  while (hi / lo > 1.01) {
    const double mid = std::sqrt(lo * hi);
    (misfit(mid) <= target ? lo : hi) = mid;
  }
  return lo;
}

} // namespace dlm
