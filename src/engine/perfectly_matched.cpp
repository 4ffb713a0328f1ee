#include "dlm/engine/perfectly_matched.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace dlm {

double PmlProfile::damping_for(double R, double v, int T, double a) {
  // int_0^L d0 (x/L)^2 dx = d0 L / 3; two-way amplitude exp(-2 d0 L / (3 v)) = R.
  return 3.0 * v * std::log(1.0 / R) / (2.0 * T * a);
}

namespace {
constexpr int kVoigt[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
}

template <class Scalar>
PerfectlyMatchedLayer<Scalar>::PerfectlyMatchedLayer(const FccLayout &L, double spacing, double dt,
                                                     const PmlProfile &p,
                                                     const std::function<Mat6(int)> &C,
                                                     const std::function<double(int)> &mass)
    : L_(L), region_of_(L.padded_size(), -1), inv_8a_(1.0 / (8.0 * spacing)) {
  const int n[3] = {L.nx, L.ny, L.nz};
  for (int f = 0; f < 6; ++f)
    if (p.thickness[f] > 0 && p.periodic[f / 2])
      throw std::invalid_argument("PML on a periodic axis");
  if (p.order != 2 && p.order != 4)
    throw std::invalid_argument("PML difference order " + std::to_string(p.order) +
                                "; allowed: 2 or 4");
  if (p.order == 2) {
    w_near_ = 1;
    w_far_ = 0;
  }
  // Depth fraction into each axis's layer (0 outside), and whether the site
  // is within two index points of a layer (the margin the differences reach).
  auto depth = [&](int ax, int c) {
    const int lo = p.thickness[2 * ax], hi = p.thickness[2 * ax + 1];
    if (lo > 0 && c < lo)
      return double(lo - c) / lo;
    if (hi > 0 && c > n[ax] - 1 - hi)
      return double(c - (n[ax] - 1 - hi)) / hi;
    return 0.0;
  };
  auto near = [&](int ax, int c) {
    const int lo = p.thickness[2 * ax], hi = p.thickness[2 * ax + 1];
    return (lo > 0 && c < lo + 2) || (hi > 0 && c > n[ax] - 3 - hi);
  };
  std::vector<Site> margin;
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m) {
        const int c[3] = {i, j, FccLayout::k_of(i, j, m)};
        Site s{};
        s.slot = L.index(i, j, m);
        s.parity = FccLayout::parity(i, j);
        bool in = false, ring = false;
        for (int ax = 0; ax < 3; ++ax) {
          const double x = depth(ax, c[ax]);
          ring = ring || near(ax, c[ax]);
          if (x > 0) {
            in = true;
            const double d = p.d0 * x * x, al = p.alpha_max * (1 - x + p.alpha_floor * x);
            const double b = std::exp(-(d + al) * dt);
            s.b[ax] = float(b);
            s.c[ax] = float(d + al > 0 ? d / (d + al) * (b - 1) : 0.0);
          }
        }
        s.stretched = in;
        if (in)
          region_.push_back(s);
        else if (ring)
          margin.push_back(s);
      }
  for (std::size_t r = 0; r < region_.size(); ++r)
    layer_.push_back(int(r));
  region_.insert(region_.end(), margin.begin(), margin.end());
  for (std::size_t r = 0; r < region_.size(); ++r)
    region_of_[region_[r].slot] = int(r);
  // Halo slots of periodic axes take their image's region id.
  for (int i = -2; i < L.nx + 2; ++i)
    for (int j = -2; j < L.ny + 2; ++j)
      for (int m = 0; m < L.nzh; ++m) {
        const int c[3] = {i, j, FccLayout::k_of(i, j, m)};
        bool inside = true, wraps = true;
        for (int ax = 0; ax < 3; ++ax)
          if (c[ax] < 0 || c[ax] >= n[ax]) {
            inside = false;
            wraps = wraps && p.periodic[ax];
          }
        if (!inside && wraps)
          region_of_[L.index(i, j, m)] = region_of_[halo_source(L, p.periodic, i, j, m)];
      }
  C_.resize(81 * region_.size());
  for (std::size_t r = 0; r < region_.size(); ++r) {
    const Mat6 c6 = C(region_[r].slot);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            C_[81 * r + 27 * a + 9 * b + 3 * i + j] = c6(kVoigt[i][a], kVoigt[j][b]);
  }
  // The differences give a force density; a site holds the volume 2 a^3
  // (one site per two cubic cells).
  const double volume = 2 * spacing * spacing * spacing;
  for (int l : layer_)
    inv_m_dt2_.push_back(dt * dt * volume / mass(region_[l].slot));
  phi_.assign(9 * layer_.size(), Scalar(0));
  psi_.assign(9 * layer_.size(), Scalar(0));
  sig_.assign(9 * region_.size(), 0.0);
  dsig_.assign(9 * region_.size(), 0.0);
  // The 4 nearest neighbours on each side of each axis: +-1 along the axis,
  // +-1 along one of the other two.
  for (int par = 0; par < 2; ++par)
    for (int ax = 0; ax < 3; ++ax)
      for (int side = 0; side < 2; ++side) {
        int q = 0;
        for (int other = 0; other < 3; ++other) {
          if (other == ax)
            continue;
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            int d[3] = {0, 0, 0};
            d[ax] = side ? 1 : -1;
            d[other] = sgn;
            nb_off_[par][ax][side][q++] = L.offset(d[0], d[1], d[2], par);
          }
        }
        int d[3] = {0, 0, 0};
        d[ax] = side ? 2 : -2;
        nb2_off_[par][ax][side] = L.offset(d[0], d[1], d[2], par);
      }
}

template <class Scalar>
void PerfectlyMatchedLayer<Scalar>::apply(const Scalar *ux, const Scalar *uy, const Scalar *uz,
                                          Scalar *px, Scalar *py, Scalar *pz) {
  const Scalar *u[3] = {ux, uy, uz};
  const int nreg = int(region_.size()), nlay = int(layer_.size());
  // Pass A: gradients, phi, sigma~ and sum_b C_ab phi_b on the region.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < nreg; ++r) {
    const Site &s = region_[r];
    double G[3][3], phi[3][3] = {};
    for (int b = 0; b < 3; ++b)
      for (int j = 0; j < 3; ++j) {
        double sum = 0;
        for (int q = 0; q < 4; ++q)
          sum += double(u[j][s.slot + nb_off_[s.parity][b][1][q]]) -
                 double(u[j][s.slot + nb_off_[s.parity][b][0][q]]);
        const double far = double(u[j][s.slot + nb2_off_[s.parity][b][1]]) -
                           double(u[j][s.slot + nb2_off_[s.parity][b][0]]);
        G[b][j] = (w_near_ * sum + w_far_ * far) * inv_8a_; // 4th: 4/3 sum/(8a) - 1/3 far/(4a)
      }
    if (r < nlay)
      for (int b = 0; b < 3; ++b)
        for (int j = 0; j < 3; ++j) {
          Scalar &f = phi_[9 * r + 3 * b + j];
          f = Scalar(s.b[b] * double(f) + s.c[b] * G[b][j]);
          phi[b][j] = double(f);
        }
    const double *C = &C_[81 * std::size_t(r)];
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < 3; ++i) {
        double sg = 0, ds = 0;
        for (int b = 0; b < 3; ++b)
          for (int j = 0; j < 3; ++j) {
            const double c = C[27 * a + 9 * b + 3 * i + j];
            sg += c * (G[b][j] + phi[b][j]);
            ds += c * phi[b][j];
          }
        sig_[9 * r + 3 * a + i] = sg;
        dsig_[9 * r + 3 * a + i] = ds;
      }
  }
  // Pass B: psi and the force difference on the layer sites.
  Scalar *p[3] = {px, py, pz};
#pragma omp parallel for schedule(static)
  for (int l = 0; l < nlay; ++l) {
    const Site &s = region_[layer_[l]];
    double df[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a) {
      double Ds[3] = {0, 0, 0}, Dd[3] = {0, 0, 0};
      for (int side = 0; side < 2; ++side)
        for (int q = 0; q < 5; ++q) {
          const int off = q < 4 ? nb_off_[s.parity][a][side][q] : nb2_off_[s.parity][a][side];
          const int rr = region_of_[s.slot + off];
          if (rr < 0)
            continue;
          const double sg = (side ? 1.0 : -1.0) * (q < 4 ? w_near_ : w_far_);
          for (int i = 0; i < 3; ++i) {
            Ds[i] += sg * sig_[9 * rr + 3 * a + i];
            Dd[i] += sg * dsig_[9 * rr + 3 * a + i];
          }
        }
      for (int i = 0; i < 3; ++i) {
        Scalar &ps = psi_[9 * l + 3 * a + i];
        ps = Scalar(s.b[a] * double(ps) + s.c[a] * Ds[i] * inv_8a_);
        df[i] += Dd[i] * inv_8a_ + double(ps);
      }
    }
    for (int i = 0; i < 3; ++i)
      p[i][s.slot] += Scalar(inv_m_dt2_[l] * df[i]);
  }
}

template class PerfectlyMatchedLayer<float>;
template class PerfectlyMatchedLayer<double>;

} // namespace dlm
