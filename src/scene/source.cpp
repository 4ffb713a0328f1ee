#include "dlm/scene/source.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace dlm {

std::vector<SiteWeight> spread_weights(const std::array<double, 3> &x, double a,
                                       const std::array<int, 3> &points,
                                       const std::array<double, 3> &origin) {
  std::array<int, 3> base;
  std::array<double, 3> frac;
  for (int c = 0; c < 3; ++c) {
    const double q = (x[c] - origin[c]) / a;
    base[c] = int(std::floor(q));
    frac[c] = q - base[c];
  }
  std::map<std::array<int, 3>, double> acc;
  for (int corner = 0; corner < 8; ++corner) {
    std::array<int, 3> p;
    double w = 1.0;
    for (int c = 0; c < 3; ++c) {
      const int bit = (corner >> c) & 1;
      p[c] = base[c] + bit;
      w *= bit ? frac[c] : 1.0 - frac[c];
    }
    if (w == 0.0)
      continue;
    if (((p[0] + p[1] + p[2]) & 1) == 0) {
      acc[p] += w;
    } else {
      for (int c = 0; c < 3; ++c)
        for (int s : {-1, 1}) {
          auto q = p;
          q[c] += s;
          acc[q] += w / 6.0;
        }
    }
  }
  std::vector<SiteWeight> out;
  double total = 0.0;
  for (const auto &[p, w] : acc) {
    bool inside = true;
    for (int c = 0; c < 3; ++c)
      inside = inside && p[c] >= 0 && p[c] < points[c];
    if (inside && w != 0.0) {
      out.push_back({p, w});
      total += w;
    }
  }
  for (auto &sw : out)
    sw.w /= total;
  return out;
}

std::vector<SiteForce> moment_forces(const std::array<double, 3> &x, const std::array<double, 6> &M,
                                     double a, const std::array<int, 3> &points,
                                     const std::array<double, 3> &origin) {
  // Full symmetric tensor from Voigt-ordered components.
  const double T[3][3] = {{M[0], M[5], M[4]}, {M[5], M[1], M[3]}, {M[4], M[3], M[2]}};
  std::map<std::array<int, 3>, std::array<double, 3>> acc;
  for (int j = 0; j < 3; ++j) {
    for (int s : {-1, 1}) {
      auto xs = x;
      xs[j] += s * a;
      // d w / d x0_j by central difference: (w(x0 + a e_j) - w(x0 - a e_j)) / 2a
      for (const auto &sw : spread_weights(xs, a, points, origin)) {
        auto &f = acc[sw.site];
        for (int i = 0; i < 3; ++i)
          f[i] += T[i][j] * s * sw.w / (2.0 * a);
      }
    }
  }
  std::vector<SiteForce> out;
  for (const auto &[p, f] : acc)
    out.push_back({p, f});
  return out;
}

double ricker(double t, double f0, double t0) {
  const double x = M_PI * f0 * (t - t0);
  return (1.0 - 2.0 * x * x) * std::exp(-x * x);
}

double sampled(double t, const std::vector<double> &ts, const std::vector<double> &vs) {
  if (ts.empty() || t < ts.front() || t > ts.back())
    return 0.0;
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  if (it == ts.end())
    return vs.back();
  const size_t i = size_t(it - ts.begin());
  if (i == 0)
    return vs.front();
  const double w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
  return (1 - w) * vs[i - 1] + w * vs[i];
}

} // namespace dlm
