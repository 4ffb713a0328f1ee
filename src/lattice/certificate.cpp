#include "dlm/lattice/certificate.hpp"

#include <cmath>
#include <complex>
#include <sstream>

namespace dlm {
namespace {

Vec3 position(const Offset &d, double a) { return a * Vec3(d[0], d[1], d[2]); }

std::string fmt_k(const Vec3 &k, double a) {
  std::ostringstream s;
  s.precision(4);
  s << "k*a/pi = (" << k[0] * a / M_PI << ", " << k[1] * a / M_PI << ", " << k[2] * a / M_PI << ")";
  return s.str();
}

} // namespace

Eigen::Matrix3cd dynamical_matrix(const Stencil &st, double spacing, const Vec3 &k) {
  // D(k) = sum_d K_d (exp(i k.x_d) - 1), using K_0 = -sum_d K_d (translation
  // invariance); cos(phi) - 1 = -2 sin^2(phi/2) avoids cancellation at small k.
  Eigen::Matrix3cd D = Eigen::Matrix3cd::Zero();
  const auto &offsets = stencil_offsets();
  for (int n = 0; n < kStencilCount; ++n) {
    const double phase = k.dot(position(offsets[n], spacing));
    const double h = std::sin(0.5 * phase);
    D += st.neighbour[n].cast<std::complex<double>>() *
         std::complex<double>(-2.0 * h * h, std::sin(phase));
  }
  return D;
}

Vec3 dynamical_eigenvalues(const Stencil &st, double spacing, const Vec3 &k) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3cd> eig(dynamical_matrix(st, spacing, k),
                                                      Eigen::EigenvaluesOnly);
  return eig.eigenvalues();
}

Certificate certify(const Medium &m, const StiffnessInversion &inv, const Coefficients &c,
                    const CertificateOptions &opt) {
  const double a = inv.spacing();
  const Stencil st = build_stencil(inv.springs(), c);
  Certificate cert;
  cert.mass = m.rho * inv.springs().volume_per_particle();

  // Candidate wavevectors: the grid (which contains X = (pi/a)(1,0,0)) plus
  // the FCC high-symmetry points L, W, K, U (cube edge 2a).
  std::vector<Vec3> ks;
  const int n = std::max(4, opt.grid);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l) {
        if (2 * i == n && 2 * j == n && 2 * l == n)
          continue; // Gamma: the three acoustic zeros
        ks.emplace_back((M_PI / a) * Vec3(2.0 * i / n - 1.0, 2.0 * j / n - 1.0, 2.0 * l / n - 1.0));
      }
  const double q = M_PI / a; // 2 pi / (2a)
  for (const Vec3 &p : {Vec3(1, 0, 0), Vec3(0.5, 0.5, 0.5), Vec3(1, 0.5, 0), Vec3(0.75, 0.75, 0),
                        Vec3(1, 0.25, 0.25)}) {
    // every signed permutation, so anisotropic media are scanned fully
    const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto &pm : perm)
      for (int s = 0; s < 8; ++s) {
        Vec3 v(p[pm[0]], p[pm[1]], p[pm[2]]);
        for (int b = 0; b < 3; ++b)
          if (s & (1 << b))
            v[b] = -v[b];
        ks.push_back(q * v);
      }
  }

  double lmin = INFINITY, lmax = -INFINITY;
  // Relative eigenvalue min / |k|^2-like scale: near Gamma every eigenvalue
  // tends to 0, so the minimum is judged relative to the local scale too.
  for (const auto &k : ks) {
    const Vec3 e = dynamical_eigenvalues(st, a, k);
    if (e[0] < lmin) {
      lmin = e[0];
      cert.k_at_min = k;
    }
    if (e[2] > lmax) {
      lmax = e[2];
      cert.k_at_max = k;
    }
  }
  // Local refinement of both extremes by pattern search.
  auto refine = [&](Vec3 k, double val, int idx, double sign) {
    double step = 0.25 * M_PI / a / n;
    while (step > 1e-7 / a) {
      bool improved = false;
      for (int axis = 0; axis < 3; ++axis)
        for (double sg : {-1.0, 1.0}) {
          Vec3 t = k;
          t[axis] += sg * step;
          const double v = dynamical_eigenvalues(st, a, t)[idx];
          if (sign * v > sign * val) {
            val = v;
            k = t;
            improved = true;
          }
        }
      if (!improved)
        step *= 0.5;
    }
    return std::pair{k, val};
  };
  std::tie(cert.k_at_max, lmax) = refine(cert.k_at_max, lmax, 2, +1.0);
  if (lmin < 0)
    std::tie(cert.k_at_min, lmin) = refine(cert.k_at_min, lmin, 0, -1.0);
  cert.scan_points = int(ks.size());
  cert.lambda_max = lmax;
  cert.min_eig_ratio = lmin / lmax;
  // Rounding in D(k) is ~1e-15 lambda_max; anything below -1e-10 is real.
  cert.stable = lmax > 0 && cert.min_eig_ratio > -1e-10;
  cert.dt_max = lmax > 0 ? 2.0 * std::sqrt(cert.mass / lmax) : 0.0;
  cert.vp_max = max_qp_velocity(m);
  cert.courant = cert.vp_max * cert.dt_max / a;
  std::ostringstream v;
  v.precision(4);
  if (cert.stable) {
    v << "stable: D(k) >= 0 over the zone (min/max eigenvalue " << cert.min_eig_ratio
      << "); dt_max = " << cert.dt_max << " s, Courant number " << cert.courant;
  } else {
    cert.growth_rate = std::sqrt(-lmin / cert.mass);
    v << "lattice-unstable: D(k) has eigenvalue " << lmin << " N/m (" << cert.min_eig_ratio
      << " of the largest) at " << fmt_k(cert.k_at_min, a) << "; that mode grows as exp("
      << cert.growth_rate << " t/s) at any time step";
  }
  cert.verdict = v.str();
  return cert;
}

void require_stable(const Certificate &cert, const std::string &field) {
  if (!cert.stable)
    throw InputError(
        field + ": C is positive definite, but the lattice is unstable for it: " + cert.verdict +
        ". Allowed: media whose dynamical matrix is positive semi-definite "
        "(weaker anisotropy)");
}

PhaseError phase_error(const Medium &m, const StiffnessInversion &inv, const Coefficients &c,
                       double ppw, int directions) {
  const double a = inv.spacing();
  const Stencil st = build_stencil(inv.springs(), c);
  const double mass = m.rho * inv.springs().volume_per_particle();
  const double kmag = 2.0 * M_PI / (ppw * a);
  PhaseError pe;
  pe.ppw = ppw;
  pe.min.setConstant(INFINITY);
  pe.max.setConstant(-INFINITY);
  const auto dirs = sphere_directions(directions);
  for (const auto &dir : dirs) {
    const Vec3 lam = dynamical_eigenvalues(st, a, kmag * dir);
    const Vec3 vc = christoffel_velocities(m, dir);
    for (int w = 0; w < 3; ++w) {
      const double vl = std::sqrt(std::max(0.0, lam[w] / mass)) / kmag;
      const double err = vl / vc[w] - 1.0;
      pe.mean[w] += err / dirs.size();
      pe.min[w] = std::min(pe.min[w], err);
      pe.max[w] = std::max(pe.max[w], err);
    }
  }
  for (int w = 0; w < 3; ++w)
    pe.max_abs[w] = std::abs(pe.min[w]) > std::abs(pe.max[w]) ? pe.min[w] : pe.max[w];
  return pe;
}

} // namespace dlm
