#include "dlm/plan/echo.hpp"

#include "dlm/scene/absorbing.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace dlm {

const char *reflector_name(FaceReflector r) {
  switch (r) {
  case FaceReflector::Open:
    return "periodic";
  case FaceReflector::Rigid:
    return "rigid face";
  case FaceReflector::FreeSurface:
    return "free surface";
  case FaceReflector::Sponge:
    return "sponge";
  case FaceReflector::OctahedralPml:
    return "octahedral PML";
  case FaceReflector::MultiaxialPml:
    return "multi-axial octahedral PML";
  case FaceReflector::PositivePml:
    return "positive-form PML";
  }
  return "?";
}

std::array<FaceLayer, 6> scene_face_layers(const Scene &scene, double vp_max) {
  const AbsorbingSpec &A = scene.absorbing;
  const double a = scene.grid.spacing;
  // As engine_options.cpp and the engine choose (one process): the
  // octahedral form where it fits, over one anisotropic medium its
  // multi-axial variant, a scene's sized default that cannot take it the
  // sponge, else the positive form.
  FaceLayer layer;
  layer.thickness = A.thickness;
  layer.reflection = A.reflection;
  layer.alpha = M_PI * pml_shift_frequency(scene, vp_max); // as engine_options.cpp sets it
  const double strength = A.strength > 0 ? A.strength : kDefaultAbsorbingStrength;
  if (A.thickness > 0)
    layer.eta_max = absorbing_eta_max(strength, A.thickness, vp_max, a);
  const bool one_medium = !scene.model && scene.regions.size() == 1;
  if (A.thickness == 0)
    layer.kind = FaceReflector::Rigid;
  else if (A.absorber == Absorber::Sponge)
    layer.kind = FaceReflector::Sponge;
  else if (octahedral_pml_fits(scene))
    layer.kind = FaceReflector::OctahedralPml;
  else if (one_medium && !scene.free_surface)
    layer.kind = FaceReflector::MultiaxialPml;
  else if (A.sized)
    layer.kind = FaceReflector::Sponge;
  else
    layer.kind = FaceReflector::PositivePml;
  std::array<FaceLayer, 6> faces;
  for (int f = 0; f < 6; ++f) {
    const int ax = f / 2;
    if (scene.grid.periodic[ax])
      faces[f].kind = FaceReflector::Open;
    else if (f == 4 && scene.free_surface)
      faces[f].kind = FaceReflector::FreeSurface;
    else if (A.faces[f])
      faces[f] = layer;
    else
      faces[f].kind = FaceReflector::Rigid;
  }
  return faces;
}

double sponge_reflection(double omega, double theta, double v, double a, int T, double eta_max) {
  // Site j of the chain (j = 0 the layer's inner edge, T the grid's edge,
  // T + 1 the rigid wall) obeys
  //   u_{j+1} + u_{j-1} = beta_j u_j,
  //   beta_j = 2 + (v^2 kt^2 - omega^2 - i omega eta_j) a^2 / v^2.
  // From u_{T+1} = 0, u_T = 1 the recursion runs to the interior, where
  // u_j = A z^j + B z^-j with z + 1/z = beta_0.
  using C = std::complex<double>;
  const double s = v * v / (a * a), kt = omega * std::sin(theta) / v;
  const double beta_free = 2 + (v * v * kt * kt - omega * omega) / s;
  if (std::abs(beta_free) >= 2)
    return NAN; // evanescent along the normal, or above the chain's band
  C next = 0, here = 1;
  for (int j = T; j >= 0; --j) {
    const double d = T > 0 ? double(j) / T : 0.0;
    const C beta = beta_free - C(0, 1) * omega * eta_max * d * d / s;
    const C before = beta * here - next;
    next = here;
    here = before;
  }
  // here = u_{-1}, next = u_0.
  const C z = std::polar(1.0, std::acos(beta_free / 2));
  const C A = (here - next * z) / (1.0 / z - z), B = next - A;
  return std::abs(B / A);
}

namespace {

// Measured echoes, % of the incident amplitude, at 0, 15, ..., 75 degrees and
// 5, 10, 20 points per wavelength (perf/RESULTS.md, "Echoes by angle, wave and
// points per wavelength"; 12 sites). S rows: the larger of SH and P-SV.
struct EchoTable {
  double p[3][6], s[3][6];
};
constexpr EchoTable kOctahedral{{{4.3, 5.8, 4.7, 2.7, 0.11, 0.58},
                                 {0.79, 0.88, 0.71, 0.40, 0.25, 0.91},
                                 {0.41, 0.41, 0.43, 0.48, 0.53, 0.56}},
                                {{1.2, 1.0, 0.84, 0.70, 0.83, 2.0},
                                 {0.35, 0.35, 0.36, 0.40, 0.48, 2.4},
                                 {0.72, 0.72, 0.70, 0.68, 0.63, 1.7}}};
constexpr EchoTable kPositive{{{1.2, 1.7, 0.92, 0.25, 0.17, 3.9},
                               {0.22, 0.23, 0.18, 0.10, 0.39, 6.8},
                               {0.04, 0.05, 0.10, 0.33, 1.4, 10}},
                              {{0.71, 0.65, 0.56, 0.46, 0.59, 7.1},
                               {0.18, 0.21, 0.36, 0.71, 1.5, 10},
                               {0.83, 0.93, 1.8, 2.6, 4.4, 17}}};
// VTI tilted 60, 10 ppw only, multi-axial 0.096: every ppw.
constexpr EchoTable kMultiaxial{{{2.0, 2.1, 0.71, 0.61, 1.9, 10},
                                 {2.0, 2.1, 0.71, 0.61, 1.9, 10},
                                 {2.0, 2.1, 0.71, 0.61, 1.9, 10}},
                                {{0.58, 0.53, 0.81, 1.5, 4.4, 22},
                                 {0.58, 0.53, 0.81, 1.5, 4.4, 22},
                                 {0.58, 0.53, 0.81, 1.5, 4.4, 22}}};

double interpolate(const double (&row)[3][6], double theta, double ppw) {
  const double deg = std::clamp(theta * 180 / M_PI, 0.0, 75.0);
  const int i = std::min(4, int(deg / 15));
  const double fa = deg / 15 - i;
  const double lp = std::clamp(std::log2(ppw / 5), 0.0, 2.0); // 5, 10, 20 -> 0, 1, 2
  const int k = std::min(1, int(lp));
  const double fp = lp - k;
  auto at = [&](int kk) { return (1 - fa) * row[kk][i] + fa * row[kk][i + 1]; };
  return 0.01 * ((1 - fp) * at(k) + fp * at(k + 1));
}

} // namespace

double pml_reflection(FaceReflector kind, bool p, double theta, double ppw) {
  const EchoTable &t = kind == FaceReflector::OctahedralPml ? kOctahedral
                       : kind == FaceReflector::PositivePml ? kPositive
                                                            : kMultiaxial;
  return interpolate(p ? t.p : t.s, theta, ppw);
}

double cfs_pml_reflection(double reflection, double alpha, double omega, double theta) {
  if (!(reflection > 0))
    return 0.0;
  const double w2 = omega * omega;
  return std::pow(reflection, std::cos(theta) * w2 / (w2 + alpha * alpha));
}

namespace {

// The fraction of a Ricker's energy (peak f0, centred at t0) before time t.
double ricker_energy_before(double f0, double t) {
  constexpr int n = 400;
  const double span = 3.0 / f0; // |tau| beyond which exp(-2 (pi f0 tau)^2) < 1e-38
  if (t <= -span)
    return 0.0;
  if (t >= span)
    return 1.0;
  double all = 0, before = 0;
  for (int i = 0; i <= n; ++i) {
    const double tau = -span + 2 * span * i / n, u = std::pow(M_PI * f0 * tau, 2);
    const double w = std::pow((1 - 2 * u), 2) * std::exp(-2 * u);
    all += w;
    if (tau <= t)
      before += w;
  }
  return before / all;
}

// The continuum's plane waves along n: speeds (qS2, qS1, qP) and
// polarisations (columns), from the Christoffel matrix.
struct Waves {
  Vec3 v;
  Mat3 e;
  Waves(const Medium &m, const Vec3 &n) {
    Eigen::SelfAdjointEigenSolver<Mat3> chr(christoffel(m.C, n) / m.rho);
    v = chr.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    e = chr.eigenvectors();
  }
};

Mat3 moment_of(const std::array<double, 6> &m) {
  Mat3 M;
  M << m[0], m[5], m[4], m[5], m[1], m[3], m[4], m[3], m[2];
  return M;
}

// The point on face f's reflecting plane: the middle of its layer, or the
// grid's edge (rigid face, free surface).
double face_plane(const Scene &scene, const FaceLayer &L, int f) {
  const GridSpec &g = scene.grid;
  const int ax = f / 2;
  const double depth = L.thickness > 0 ? 0.5 * L.thickness * g.spacing : 0.0;
  return f % 2 == 0 ? g.origin[ax] + depth : g.origin[ax] + g.extent(ax) - depth;
}

Vec3 mirror(const Vec3 &x, int ax, double plane) {
  Vec3 y = x;
  y[ax] = 2 * plane - x[ax];
  return y;
}

} // namespace

EchoPrediction predict_echo(const Scene &scene, const std::array<FaceLayer, 6> &faces,
                            const Medium &medium, const SourceSpec &src, const SourceBand &band,
                            const Vec3 &xs, const Vec3 &xr, double a) {
  EchoPrediction out;
  const double r = (xr - xs).norm();
  if (r < 1e-9 * a)
    return out;
  const bool moment = src.kind == SourceSpec::Kind::MomentTensor;
  const Vec3 F(src.direction[0], src.direction[1], src.direction[2]);
  const Mat3 M = moment_of(src.moment);
  const double t0 = src.t0 ? *src.t0 : 1.2 / src.f0, T_end = scene.time.duration;
  const bool ricker = src.wavelet == SourceSpec::Wavelet::Ricker;
  // The part of an arrival at time t (from the source's start) that is recorded.
  auto recorded = [&](double t) {
    return ricker ? ricker_energy_before(src.f0, T_end - t0 - t) : (t < T_end ? 1.0 : 0.0);
  };
  // Far-field energy of sheet q leaving along d, over distance L (times 1 / L^2).
  auto energy = [&](const Waves &t, int q, const Vec3 &d, double L) {
    const double proj = t.e.col(q).dot(moment ? Vec3(M * d) : F), v = t.v[q];
    return proj * proj / std::pow(v, moment ? 6 : 4) / (L * L) * recorded(L / v);
  };
  const Waves direct(medium, (xr - xs) / r);
  double e_direct = 0;
  for (int q = 0; q < 3; ++q)
    e_direct += energy(direct, q, (xr - xs) / r, r);
  if (!(e_direct > 0))
    return out;

  // The band's power-weighted R^2 of a face for sheet q at angle theta.
  auto reflected = [&](const FaceLayer &L, int q, double theta, double v) {
    switch (L.kind) {
    case FaceReflector::Rigid:
    case FaceReflector::FreeSurface:
      return 1.0;
    case FaceReflector::Open:
      return 0.0;
    case FaceReflector::Sponge: {
      double num = 0, den = 0;
      for (std::size_t i = 0; i < band.omega.size(); ++i) {
        const double R = sponge_reflection(band.omega[i], theta, v, a, L.thickness, L.eta_max);
        num += band.power[i] * (std::isnan(R) ? 0.0 : R * R);
        den += band.power[i];
      }
      return den > 0 ? num / den : 0.0;
    }
    default: {
      double num = 0, den = 0;
      for (std::size_t i = 0; i < band.omega.size(); ++i) {
        const double w = band.omega[i];
        if (!(w > 0))
          continue;
        const double R = std::max(pml_reflection(L.kind, q == 2, theta, 2 * M_PI * v / (w * a)),
                                  cfs_pml_reflection(L.reflection, L.alpha, w, theta));
        num += band.power[i] * R * R;
        den += band.power[i];
      }
      return den > 0 ? num / den : 0.0;
    }
    }
  };
  // An echo off face f, or off faces f and then g (an edge or corner of the
  // box, or a free surface's corner with a layer): the receiver's image
  // across each; each face reflects at the straight image path's angle to it
  // (a reflection keeps the path's components' sizes).
  double e_echo = 0, worst = 0;
  auto add = [&](int f, int g) {
    Vec3 image = mirror(xr, f / 2, face_plane(scene, faces[f], f));
    if (g >= 0)
      image = mirror(image, g / 2, face_plane(scene, faces[g], g));
    const Vec3 path = image - xs;
    const double L = path.norm();
    const Vec3 d = path / L;
    auto angle = [&](int face) { return std::acos(std::min(1.0, std::abs(d[face / 2]))); };
    const Waves t(medium, d);
    // The face named for it: a layer rather than the free surface.
    const bool surface_first = faces[f].kind == FaceReflector::FreeSurface;
    const int named = surface_first && g >= 0 ? g : f;
    for (int q = 0; q < 3; ++q) {
      double e = reflected(faces[f], q, angle(f), t.v[q]) * energy(t, q, d, L);
      if (g >= 0)
        e *= reflected(faces[g], q, angle(g), t.v[q]);
      e_echo += e;
      if (e > worst) {
        worst = e;
        out.face = named;
        out.via_surface = g >= 0 && (surface_first || faces[g].kind == FaceReflector::FreeSurface);
        out.sheet = q;
        out.angle_deg = angle(named) * 180 / M_PI;
      }
    }
  };
  auto reflects = [&](int f) { return faces[f].kind != FaceReflector::Open; };
  for (int f = 0; f < 6; ++f) {
    // The free surface's own echo is the scene's physics, not an error.
    if (reflects(f) && faces[f].kind != FaceReflector::FreeSurface)
      add(f, -1);
    // Two faces of one axis make two paths (either first); of two axes, one.
    for (int g = 0; g < 6; ++g)
      if (g != f && (g > f || g / 2 == f / 2) && reflects(f) && reflects(g))
        add(f, g);
  }
  out.misfit = std::sqrt(e_echo / e_direct);
  out.share = e_echo > 0 ? worst / e_echo : 0.0;
  return out;
}

} // namespace dlm
