#include "dlm/engine/perfectly_matched.hpp"

#include "dlm/engine/spring_gather.hpp"
#include "dlm/lattice/heterogeneity.hpp"
#include "dlm/lattice/positive_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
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

// What the stretching of one axis does at one place: psi <- b psi + c q.
struct Stretch {
  float b = 1, c = 0;
  bool on() const { return c != 0; }
};

// Depth into axis ax's layer of a point at coordinate x (0 outside, 1 at the
// outer edge and beyond), on a grid of n points along it.
double layer_depth(const PmlProfile &p, int ax, int n, double x) {
  const int tl = p.thickness[2 * ax], th = p.thickness[2 * ax + 1];
  if (tl > 0 && x < tl)
    return std::min(1.0, (tl - x) / tl);
  if (th > 0 && x > n - 1 - th)
    return std::min(1.0, (x - (n - 1 - th)) / th);
  return 0.0;
}

// The CFS recursive convolution at squared damping depth f2 (d = d0 f2) and
// depth F for the shift: 1/s = 1 - d / (d + alpha + i omega).
Stretch cfs_stretch(const PmlProfile &p, double f2, double F, double dt) {
  Stretch s;
  const double d = p.d0 * f2, al = p.alpha_max * (1 - F + p.alpha_floor * F);
  const double b = std::exp(-(d + al) * dt);
  s.b = float(b);
  s.c = float(d + al > 0 ? d / (d + al) * (b - 1) : 0.0);
  return s;
}
} // namespace

template <class Scalar>
void PerfectlyMatchedLayer<Scalar>::build_differences(const SiteMedium &med, double dt,
                                                      const PmlProfile &p) {
  const FccLayout &L = med.layout;
  L_ = L;
  region_of_.assign(L.padded_size(), -1);
  inv_8a_ = 1.0 / (8.0 * med.spacing);
  const double spacing = med.spacing;
  // The stiffness a site's coefficients give (linear in them).
  const StiffnessInversion inv(med.spacing);
  auto C = [&](int s) { return inv.reconstruct(med.coefficients_at(std::size_t(s))); };
  auto mass = [&](int s) { return med.mass_at(std::size_t(s)); };
  const int n[3] = {L.nx, L.ny, L.nz};
  if (p.order != 2 && p.order != 4)
    throw std::invalid_argument("PML difference order " + std::to_string(p.order) +
                                "; allowed: 2 or 4");
  if (p.order == 2) {
    w_near_ = 1;
    w_far_ = 0;
  }
  // Whether the site is within two index points of a layer (the margin the
  // differences reach).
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
          const double x = layer_depth(p, ax, n[ax], c[ax]);
          ring = ring || near(ax, c[ax]);
          if (x > 0) {
            in = true;
            const Stretch st = cfs_stretch(p, x * x, x, dt);
            s.b[ax] = st.b;
            s.c[ax] = st.c;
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
void PerfectlyMatchedLayer<Scalar>::apply_differences(const Scalar *ux, const Scalar *uy,
                                                      const Scalar *uz, Scalar *px, Scalar *py,
                                                      Scalar *pz) {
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

// ---------------------------------------------------------------------------
// The Springs form.
namespace {

// The 6 nearest-neighbour directions an arm owner holds; the other 6 arms at
// a site are these, reversed, held by the site at the other end.
constexpr int kArmDirs = 6;
constexpr int kArmDir[kArmDirs][3] = {{1, 1, 0},  {1, -1, 0}, {1, 0, 1},
                                      {1, 0, -1}, {0, 1, 1},  {0, 1, -1}};

} // namespace

template <class Scalar> struct PerfectlyMatchedLayer<Scalar>::StretchedSprings {
  FccLayout L;
  std::array<bool, 3> periodic{};
  int n[3] = {0, 0, 0};
  static constexpr int kMargin = 3; // positions beyond a rigid face that hold arms and springs
  int lo[3] = {0, 0, 0}, ext[3] = {0, 0, 0};
  std::vector<int> id_of; // extended box point -> position id, or -1

  // Positions, by band (distance in sites from the layer), nearest first.
  struct Position {
    int c[3];
    int slot; // padded slot if a grid site, else -1
    int band;
  };
  std::vector<Position> pos;
  int n_arms = 0, n_springs = 0, n_cotangents = 0, n_corrected = 0; // prefixes of pos
  std::vector<int> corrected;                                       // grid positions, band <= 3
  std::size_t n_layer = 0;

  // One arm direction: its axes p, q, and the X sites (relative to the owner),
  // 4 counted +1/6 and 4 counted -1/6.
  struct ArmShape {
    int p, q;
    int x[8][3];
    int end, back, xp[8]; // stencil points of the far end, its mirror, and the X sites
  };
  ArmShape arm[kArmDirs];

  // The springs, as arms.
  struct SpringArm {
    int dir, sign; // arm direction, +1 if the pivot owns it, -1 reversed
    double s[3];
  };
  // A spring of the lattice (group >= 0: its coefficient group, sites 2 or
  // 3) or, in the positive form, one eigenvector of medium class `form`'s
  // positive per-site form (group -1) or null form (-2): all 12 arms,
  // coefficient c, its eigenvalue for the class's unit coefficients.
  struct SpringShape {
    int group, sites;
    int site[3][3];
    int arms;
    SpringArm a[kNearestCount];
    double c;
    int form; // positive form: its medium class
  };
  std::vector<SpringShape> springs;
  // A position's 12 arms (slot l: towards nearest_offsets()[l]) as stored:
  // by their owner (the position itself, sign +1, or the far end, -1) and
  // direction. slot_of[d][sign > 0] is the slot of arm direction d.
  struct ArmSlot {
    int owner_point, dir, sign;
  };
  ArmSlot slot[kNearestCount];
  int slot_of[kArmDirs][2];
  // Per (arm direction, owner offset from the receiving site): the weight
  // w[a] of u_t in D_a, each axis's terms merged so that one read of Y
  // serves every axis it enters.
  struct ArmTerm {
    int dir, owner_point;
    double w[3];
  };
  std::vector<ArmTerm> arm_terms;

  // Per position with arms: stretches [dir][p or q], memory, and per step the
  // difference Delta and the stretched part E = sum_a psi_a, 3 each.
  std::vector<Stretch> arm_stretch;
  std::vector<char> arms_stretched; // per position: any of its arms
  std::vector<Scalar> arm_psi;
  std::vector<Scalar> delta, extra; // in the run's scalar, like the state
  // Per position with springs, the sum of its springs as one quadratic form
  // over its 36 arm-difference components: mostly a scale times one of a few
  // shared 36 x 36 matrices (form_of >= 0; a dense product, the layer's main
  // cost), else its own list of springs (form_of = -1: own_*, a CSR).
  static constexpr int kMostShared = 64;
  std::vector<Scalar> shared;
  std::vector<int> form_of;
  std::vector<Scalar> form_scale_of;
  std::vector<int> own_ptr, own_spring;
  std::vector<double> own_c;
  // Per position with springs, per step: W = Q delta~ and Zw = Q (delta~ - delta), 36 each.
  std::vector<Scalar> W, Zw;
  // Per position with cotangents: Y, Z per arm direction.
  std::vector<Scalar> Y, Z;
  // Per corrected site: the outer stretch per axis and its memory; dt^2 / m.
  std::vector<Stretch> site_stretch;
  std::vector<Scalar> site_psi;
  std::vector<double> dt2_over_m;

  int wrap(int a, int c) const {
    if (periodic[a])
      c += c < 0 ? n[a] : (c >= n[a] ? -n[a] : 0);
    return c;
  }
  // The 19 sites of the stencil about a position (0: itself, 1 + stencil_index):
  // every point a pass reads is one of them. Per position, once: their padded
  // slots (-1 outside the grid) and, for positions with springs, their ids.
  static constexpr int kPoints = 1 + kStencilCount;
  std::vector<int> near_slot, near_id;
  const int *slots_about(int r) const { return &near_slot[std::size_t(r) * kPoints]; }
  const int *ids_about(int r) const { return &near_id[std::size_t(r) * kPoints]; }
  static constexpr int kZero[3] = {0, 0, 0};
  static int point(const int d[3]) {
    const int s = site_index(Offset{d[0], d[1], d[2]});
    if (s < 0)
      throw std::logic_error("PML: a point outside the stencil");
    return s;
  }
  int id_at(const int c0[3], const int d[3]) const {
    int e = 0;
    for (int a = 0; a < 3; ++a) {
      const int c = wrap(a, c0[a] + d[a]) - lo[a];
      if (c < 0 || c >= ext[a])
        return -1;
      e = e * ext[a] + c;
    }
    return id_of[std::size_t(e)];
  }
  // Padded slot of a grid site, or -1 outside the grid (a rigid wall: u = 0).
  int slot_at(const int c0[3], const int d[3]) const {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = wrap(a, c0[a] + d[a]);
      if (c[a] < 0 || c[a] >= n[a])
        return -1;
    }
    return L.index(c[0], c[1], FccLayout::m_of(c[2]));
  }
  // Padded slot (halo included) of a point within the padded arrays, or -1.
  int padded_slot(const int c0[3], const int d[3]) const {
    int c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = wrap(a, c0[a] + d[a]);
    if (c[0] < -2 || c[0] >= n[0] + 2 || c[1] < -2 || c[1] >= n[1] + 2 || c[2] < -2 ||
        c[2] >= n[2] + 2)
      return -1;
    return L.index(c[0], c[1], FccLayout::m_of(c[2]));
  }

  StretchedSprings(const SiteMedium &med, double dt, const PmlProfile &p);
  void apply(const Scalar *u[3], Scalar *next[3]);
};

template <class Scalar>
PerfectlyMatchedLayer<Scalar>::StretchedSprings::StretchedSprings(const SiteMedium &med, double dt,
                                                                  const PmlProfile &p)
    : L(med.layout), periodic(p.periodic) {
  n[0] = L.nx;
  n[1] = L.ny;
  n[2] = L.nz;
  // Multi-axial (M-PML, Meza-Fajardo & Papageorgiou 2008): a layer of one
  // axis also damps the other two, at `multiaxial` of its own damping.
  const double ratio = p.multiaxial;
  auto stretch = [&](int ax, const double x[3]) {
    double F = layer_depth(p, ax, n[ax], x[ax]), f2 = F * F;
    for (int b = 0; b < 3; ++b)
      if (b != ax && ratio > 0) {
        const double g = layer_depth(p, b, n[b], x[b]);
        f2 += ratio * g * g;
        F = std::max(F, g);
      }
    return F > 0 ? cfs_stretch(p, f2, F, dt) : Stretch{};
  };
  // Distance in sites from a layer (0 inside one), along the layered axes.
  auto band = [&](const int c[3]) {
    int b = 1 << 20;
    for (int ax = 0; ax < 3; ++ax) {
      const int tl = p.thickness[2 * ax], th = p.thickness[2 * ax + 1];
      if (tl > 0)
        b = std::min(b, std::max(0, c[ax] - (tl - 1)));
      if (th > 0)
        b = std::min(b, std::max(0, (n[ax] - th) - c[ax]));
    }
    return b;
  };
  // How far from a layer (band 0) each pass reaches: a site's stretched axes
  // read Y at arm owners up to 2 away, which read W at pivots up to 3 away,
  // which read arm differences up to 4 away (their X sites: 6). The extra
  // parts (E, Zw, Z) are zero beyond bands 1, 2 and 3, and so is f~ - f
  // beyond band 3. Nothing beyond is computed.
  constexpr int kArmBand = 4, kSpringBand = 3, kCotangentBand = 3, kCorrectedBand = 3;
  for (int a = 0; a < 3; ++a) {
    lo[a] = periodic[a] ? 0 : -kMargin;
    ext[a] = periodic[a] ? n[a] : n[a] + 2 * kMargin;
  }
  id_of.assign(std::size_t(ext[0]) * ext[1] * ext[2], -1);
  for (int i = lo[0]; i < lo[0] + ext[0]; ++i)
    for (int j = lo[1]; j < lo[1] + ext[1]; ++j)
      for (int k = lo[2]; k < lo[2] + ext[2]; ++k) {
        if (((i + j + k) & 1) != 0)
          continue;
        Position q{{i, j, k}, -1, 0};
        q.band = band(q.c);
        if (q.band > kArmBand)
          continue;
        const int zero[3] = {0, 0, 0};
        q.slot = slot_at(q.c, zero);
        pos.push_back(q);
      }
  std::stable_sort(pos.begin(), pos.end(),
                   [](const Position &x, const Position &y) { return x.band < y.band; });
  auto prefix = [&](int b) {
    return int(std::partition_point(pos.begin(), pos.end(),
                                    [&](const Position &x) { return x.band <= b; }) -
               pos.begin());
  };
  n_arms = int(pos.size());
  n_springs = prefix(kSpringBand);
  n_cotangents = prefix(kCotangentBand);
  n_corrected = prefix(kCorrectedBand);
  for (int r = 0; r < n_arms; ++r) {
    int e = 0;
    for (int a = 0; a < 3; ++a)
      e = e * ext[a] + (pos[r].c[a] - lo[a]);
    id_of[std::size_t(e)] = r;
  }
  for (int r = 0; r < n_corrected; ++r)
    if (pos[r].slot >= 0)
      corrected.push_back(r);
  near_slot.resize(std::size_t(n_arms) * kPoints);
  near_id.resize(std::size_t(n_springs) * kPoints);
  for (int r = 0; r < n_arms; ++r)
    for (int k = 0; k < kPoints; ++k) {
      const int *d = k == 0 ? kZero : stencil_offsets()[k - 1].data();
      near_slot[std::size_t(r) * kPoints + k] = slot_at(pos[r].c, d);
      if (r < n_springs)
        near_id[std::size_t(r) * kPoints + k] = id_at(pos[r].c, d);
    }

  // Arms: axes and X sites.
  for (int d = 0; d < kArmDirs; ++d) {
    ArmShape &A = arm[d];
    int ax[2], k = 0, third = 0;
    for (int a = 0; a < 3; ++a)
      (kArmDir[d][a] != 0 ? ax[k++] : third) = a;
    A.p = ax[0];
    A.q = ax[1];
    const int sp = kArmDir[d][A.p], sq = kArmDir[d][A.q];
    auto put = [&](int m, int dp, int dq, int de) {
      int *x = A.x[m];
      x[A.p] = dp;
      x[A.q] = dq;
      x[third] = de;
    };
    put(0, 2 * sp, 0, 0);
    put(1, sp, -sq, 0);
    put(2, sp, 0, 1);
    put(3, sp, 0, -1);
    put(4, 0, 2 * sq, 0);
    put(5, -sp, sq, 0);
    put(6, 0, sq, 1);
    put(7, 0, sq, -1);
  }
  auto dir_of = [&](const Offset &r, int &sign) {
    for (int d = 0; d < kArmDirs; ++d) {
      bool same = true, opposite = true;
      for (int a = 0; a < 3; ++a) {
        same = same && r[a] == kArmDir[d][a];
        opposite = opposite && r[a] == -kArmDir[d][a];
      }
      if (same || opposite) {
        sign = same ? 1 : -1;
        return d;
      }
    }
    throw std::logic_error("PML: a spring arm that is not a nearest-neighbour bond");
  };
  const SpringSet set(med.spacing);
  for (const Spring &sp : set.springs()) {
    SpringShape S{};
    S.group = sp.group;
    S.form = -1;
    S.sites = sp.sites;
    S.arms = sp.sites - 1;
    for (int l = 0; l < sp.sites; ++l)
      for (int a = 0; a < 3; ++a)
        S.site[l][a] = sp.site[l][a];
    for (int l = 1; l < sp.sites; ++l) {
      SpringArm &A = S.a[l - 1];
      A.dir = dir_of(sp.site[l], A.sign);
      for (int a = 0; a < 3; ++a)
        A.s[a] = sp.s[l][a];
    }
    springs.push_back(S);
  }
  // The positive form (PositiveSprings): each position with springs takes
  // the 36 eigenvector springs of its medium's positive per-site form
  // Q' = Q + N instead of the lattice's springs. On and above a free surface
  // the positions keep the lattice's cut and weighted springs and add the
  // null form N alone (group -2), its arms above the surface seeing u = 0:
  // the sum of N over all positions of a field extended by zero is zero, so
  // the forms still add up to the lattice exactly and nothing is left bare.
  // One medium only, checked below.
  std::vector<int> form_class(std::size_t(n_springs), -1);
  std::vector<double> form_scale(std::size_t(n_springs), 0.0);
  std::vector<char> surface_row(std::size_t(n_springs), 0);
  if (p.form == PmlForm::PositiveSprings) {
    std::vector<Coefficients> units;
    double form_scale_first = 0;
    for (int r = 0; r < n_springs; ++r) {
      // Above a free surface the medium is the one below it.
      int below[3] = {pos[r].c[0], pos[r].c[1], pos[r].c[2]};
      if (p.free_surface) {
        surface_row[std::size_t(r)] = below[2] <= 0;
        while (below[2] < 0)
          below[2] += 2;
      }
      const int s0 = padded_slot(below, kZero);
      if (s0 < 0)
        continue; // beyond the halo: none of its springs reaches the grid
      Coefficients u = med.coefficients_at(std::size_t(s0));
      double norm = 0;
      for (double x : u)
        norm += x * x;
      norm = std::sqrt(norm);
      for (double &x : u)
        x /= norm;
      int cls = -1;
      for (int q = 0; q < int(units.size()) && cls < 0; ++q) {
        double d = 0;
        for (int g = 0; g < kCoefficientCount; ++g)
          d = std::max(d, std::abs(u[g] - units[q][g]));
        if (d < 1e-9)
          cls = q;
      }
      // One medium, the same everywhere the layer reaches: the null form N
      // adds nothing only summed with one weight over all sites, so a
      // varying medium leaves sum_x (c_x - c) N(g_x) over, indefinite. The
      // thrust-fold model's layers grew so (1e247 in 2000 steps), and no
      // shared N covers even a 2x range of scales for the anisotropic media
      // (perf/RESULTS.md, "A positive per-site form").
      if (cls < 0 && !units.empty())
        throw PmlUnavailable(
            "the PML needs one uniform medium in its layers and the 3 sites inside them, and "
            "these hold more than one medium (its positive form is exact only there)");
      if (cls == 0 && std::abs(norm - form_scale_first) > 1e-9 * form_scale_first)
        throw PmlUnavailable("the PML needs one uniform medium in its layers and the 3 sites "
                             "inside them, and these hold one medium at more than one scale (its "
                             "positive form is exact only where the medium is uniform)");
      if (cls < 0) {
        form_scale_first = norm;
        cls = int(units.size());
        units.push_back(u);
        const PositiveForm P = positive_per_site_form(per_site_form(set, u));
        if (!P.positive())
          throw PmlUnavailable("PML form \"positive springs\": no positive per-site form "
                               "found for a medium of the layers (smallest eigenvalue " +
                               std::to_string(P.smallest) + " of the largest)");
        auto add_eigensprings = [&](const Eigen::MatrixXd &X, int group) {
          const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(X);
          for (int j = 0; j < kArmComponents; ++j) {
            SpringShape S{};
            S.group = group;
            S.form = cls;
            S.sites = 1 + kNearestCount;
            S.arms = kNearestCount;
            S.c = es.eigenvalues()[j];
            for (int l = 0; l < kNearestCount; ++l) {
              SpringArm &A = S.a[l];
              A.dir = dir_of(nearest_offsets()[l], A.sign);
              for (int a = 0; a < 3; ++a)
                A.s[a] = es.eigenvectors()(3 * l + a, j);
            }
            springs.push_back(S);
          }
        };
        add_eigensprings(P.form, -1);
        if (p.free_surface)
          add_eigensprings(P.form - per_site_form(set, u), -2);
      }
      form_class[std::size_t(r)] = cls;
      form_scale[std::size_t(r)] = norm;
    }
  }
  for (int l = 0; l < kNearestCount; ++l) {
    const Offset &r = nearest_offsets()[l];
    ArmSlot &S = slot[l];
    S.dir = dir_of(r, S.sign);
    const int owner[3] = {S.sign > 0 ? 0 : r[0], S.sign > 0 ? 0 : r[1], S.sign > 0 ? 0 : r[2]};
    S.owner_point = point(owner);
    slot_of[S.dir][S.sign > 0] = l;
  }
  struct AxisTerm {
    int dir, owner[3];
    double w;
  };
  std::vector<AxisTerm> axis_terms[3];
  for (int d = 0; d < kArmDirs; ++d)
    for (int w = 0; w < 2; ++w) {
      const int a = w == 0 ? arm[d].p : arm[d].q;
      const double sgn = w == 0 ? 1.0 : -1.0;
      axis_terms[a].push_back({d, {-kArmDir[d][0], -kArmDir[d][1], -kArmDir[d][2]}, 0.5});
      axis_terms[a].push_back({d, {0, 0, 0}, -0.5});
      for (int m = 0; m < 8; ++m)
        axis_terms[a].push_back({d,
                                 {-arm[d].x[m][0], -arm[d].x[m][1], -arm[d].x[m][2]},
                                 sgn * (m < 4 ? 1.0 : -1.0) / 12});
    }

  for (int d = 0; d < kArmDirs; ++d) {
    arm[d].end = point(kArmDir[d]);
    const int back[3] = {-kArmDir[d][0], -kArmDir[d][1], -kArmDir[d][2]};
    arm[d].back = point(back);
    for (int m = 0; m < 8; ++m)
      arm[d].xp[m] = point(arm[d].x[m]);
  }
  for (int a = 0; a < 3; ++a)
    for (const AxisTerm &T : axis_terms[a]) {
      const int owner = point(T.owner);
      auto same = [&](const ArmTerm &U) { return U.dir == T.dir && U.owner_point == owner; };
      auto it = std::find_if(arm_terms.begin(), arm_terms.end(), same);
      if (it == arm_terms.end())
        it = arm_terms.insert(arm_terms.end(), ArmTerm{T.dir, owner, {0, 0, 0}});
      it->w[a] += T.w;
    }

  // Arm stretches at the arm midpoints.
  arm_stretch.resize(std::size_t(n_arms) * kArmDirs * 2);
  for (int r = 0; r < n_arms; ++r)
    for (int d = 0; d < kArmDirs; ++d)
      for (int w = 0; w < 2; ++w) {
        const int a = w == 0 ? arm[d].p : arm[d].q;
        double mid[3];
        for (int b = 0; b < 3; ++b)
          mid[b] = pos[r].c[b] + 0.5 * kArmDir[d][b];
        arm_stretch[(std::size_t(r) * kArmDirs + d) * 2 + w] = stretch(a, mid);
      }
  arm_psi.assign(std::size_t(n_arms) * kArmDirs * 2 * 3, Scalar(0));
  arms_stretched.assign(std::size_t(n_arms), 0);
  for (std::size_t x = 0; x < arm_stretch.size(); ++x)
    if (arm_stretch[x].on())
      arms_stretched[x / (2 * kArmDirs)] = 1;
  delta.assign(std::size_t(n_arms) * kArmDirs * 3, Scalar(0));
  extra.assign(std::size_t(n_arms) * kArmDirs * 3, Scalar(0));

  // Spring coefficients (the heterogeneity rule) and free-surface weights,
  // for the springs the lattice has: those with a site in the grid; one
  // position's row at a time.
  const int ns = int(springs.size());
  std::vector<std::uint8_t> present;
  if (p.free_surface) {
    present.resize(L.padded_size());
    for (std::size_t s = 0; s < present.size(); ++s)
      present[s] = surface_code(L, s);
  }
  std::vector<double> cw(springs.size());
  auto coefficient_row = [&](int r) {
    std::fill(cw.begin(), cw.end(), 0.0);
    bool eigen_touches = slot_at(pos[r].c, kZero) >= 0;
    for (int l = 0; l < kNearestCount; ++l)
      eigen_touches = eigen_touches || slot_at(pos[r].c, nearest_offsets()[l].data()) >= 0;
    for (int k = 0; k < ns; ++k) {
      const SpringShape &S = springs[k];
      if (S.group < 0) {
        // All 12 arms: it belongs to the lattice if the pivot or an arm's end
        // is a grid site.
        if (S.form != form_class[std::size_t(r)] || (S.group == -2) != bool(surface_row[r]))
          continue;
        if (eigen_touches)
          cw[k] = form_scale[std::size_t(r)] * S.c;
        continue;
      }
      if (form_class[std::size_t(r)] >= 0 && !surface_row[std::size_t(r)])
        continue; // the position takes the positive form
      int sl[3] = {-1, -1, -1};
      bool touches = false, held = true;
      for (int l = 0; l < S.sites; ++l) {
        touches = touches || slot_at(pos[r].c, S.site[l]) >= 0;
        sl[l] = padded_slot(pos[r].c, S.site[l]);
        held = held && sl[l] >= 0;
      }
      if (!touches)
        continue;
      if (!held)
        throw std::logic_error("PML: a spring of the grid reaches past the halo");
      const Coefficients c0 = med.coefficients_at(std::size_t(sl[0]));
      double c = c0[S.group];
      if (S.sites == 2)
        c = bond_coefficient<double>(c0[S.group], med.coefficients_at(std::size_t(sl[1]))[S.group]);
      if (p.free_surface)
        c *= spring_weight<double>(present.data(), S.sites, S.group, sl[0], sl[1],
                                   S.sites == 3 ? sl[2] : sl[0]);
      cw[k] = c;
    }
  };
  // Rows that are scalings of one another share a matrix, up to kMostShared;
  // the rest keep their springs.
  std::vector<std::vector<double>> shared_rows;
  form_of.assign(std::size_t(n_springs), -1);
  form_scale_of.assign(std::size_t(n_springs), Scalar(0));
  own_ptr.assign(1, 0);
  std::vector<double> unit(springs.size());
  for (int r = 0; r < n_springs; ++r) {
    coefficient_row(r);
    double big = 0;
    for (double c : cw)
      big = std::max(big, std::abs(c));
    if (big > 0) {
      for (int k = 0; k < ns; ++k)
        unit[k] = cw[k] / big;
      int q = -1;
      for (int m = 0; m < int(shared_rows.size()) && q < 0; ++m) {
        double d = 0;
        for (int k = 0; k < ns && d < 1e-12; ++k)
          d = std::max(d, std::abs(unit[k] - shared_rows[m][k]));
        if (d < 1e-12)
          q = m;
      }
      if (q < 0 && int(shared_rows.size()) < kMostShared) {
        q = int(shared_rows.size());
        shared_rows.push_back(unit);
      }
      if (q >= 0) {
        form_of[r] = q;
        form_scale_of[r] = Scalar(big);
      } else {
        for (int k = 0; k < ns; ++k)
          if (cw[k] != 0) {
            own_spring.push_back(k);
            own_c.push_back(cw[k]);
          }
      }
    }
    own_ptr.push_back(int(own_spring.size()));
  }
  // The shared matrices: sum over springs of c s s^T in slot coordinates.
  shared.assign(shared_rows.size() * kArmComponents * kArmComponents, Scalar(0));
  for (std::size_t m = 0; m < shared_rows.size(); ++m) {
    Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kArmComponents, kArmComponents);
    for (int k = 0; k < ns; ++k) {
      if (shared_rows[m][k] == 0)
        continue;
      Eigen::VectorXd v = Eigen::VectorXd::Zero(kArmComponents);
      const SpringShape &S = springs[k];
      for (int l = 0; l < S.arms; ++l)
        for (int a = 0; a < 3; ++a)
          v[3 * slot_of[S.a[l].dir][S.a[l].sign > 0] + a] += S.a[l].s[a];
      Q += shared_rows[m][k] * v * v.transpose();
    }
    for (int i = 0; i < kArmComponents; ++i)
      for (int j = 0; j < kArmComponents; ++j)
        shared[(m * kArmComponents + i) * kArmComponents + j] = Scalar(Q(i, j));
  }
  W.assign(std::size_t(n_springs) * kArmComponents, Scalar(0));
  Zw.assign(W.size(), Scalar(0));
  Y.assign(std::size_t(n_cotangents) * kArmDirs * 3, Scalar(0));
  Z.assign(Y.size(), Scalar(0));

  site_stretch.resize(corrected.size() * 3);
  site_psi.assign(corrected.size() * 9, Scalar(0));
  for (std::size_t t = 0; t < corrected.size(); ++t) {
    const Position &q = pos[corrected[t]];
    bool in = false;
    const double at[3] = {double(q.c[0]), double(q.c[1]), double(q.c[2])};
    for (int a = 0; a < 3; ++a) {
      site_stretch[3 * t + a] = stretch(a, at);
      in = in || site_stretch[3 * t + a].on();
    }
    n_layer += in;
    double m = med.mass_at(std::size_t(q.slot));
    if (p.free_surface && q.c[2] == 0)
      m *= 0.5;
    dt2_over_m.push_back(dt * dt / m);
  }
}

template <class Scalar>
void PerfectlyMatchedLayer<Scalar>::StretchedSprings::apply(const Scalar *u[3], Scalar *next[3]) {
  // 1. Arms: Delta, the split D_p, D_q, their memory and E = sum_a psi_a.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < n_arms; ++r) {
    const int *sl = slots_about(r);
    if (!arms_stretched[r]) {
      // Plain differences only (E stays 0): the position and its 6 arm ends.
      double v0[3];
      for (int comp = 0; comp < 3; ++comp)
        v0[comp] = sl[0] < 0 ? 0.0 : double(u[comp][sl[0]]);
      for (int d = 0; d < kArmDirs; ++d) {
        const int e = sl[arm[d].end];
        const std::size_t rd = std::size_t(r) * kArmDirs + d;
        for (int comp = 0; comp < 3; ++comp)
          delta[3 * rd + comp] = Scalar((e < 0 ? 0.0 : double(u[comp][e])) - v0[comp]);
      }
      continue;
    }
    double v[kPoints][3];
    for (int k = 0; k < kPoints; ++k)
      for (int comp = 0; comp < 3; ++comp)
        v[k][comp] = sl[k] < 0 ? 0.0 : double(u[comp][sl[k]]);
    for (int d = 0; d < kArmDirs; ++d) {
      const ArmShape &A = arm[d];
      const std::size_t rd = std::size_t(r) * kArmDirs + d;
      const bool on = arm_stretch[2 * rd].on() || arm_stretch[2 * rd + 1].on();
      for (int comp = 0; comp < 3; ++comp) {
        const double D = v[A.end][comp] - v[0][comp];
        double e = 0;
        if (on) {
          double X = 0;
          for (int m = 0; m < 8; ++m)
            X += (m < 4 ? 1.0 : -1.0) * v[A.xp[m]][comp];
          X /= 6;
          const double Dw[2] = {0.5 * (D + X), 0.5 * (D - X)};
          for (int w = 0; w < 2; ++w) {
            const Stretch &st = arm_stretch[2 * rd + w];
            if (!st.on())
              continue;
            Scalar &psi = arm_psi[(2 * rd + w) * 3 + comp];
            psi = Scalar(st.b * double(psi) + st.c * Dw[w]);
            e += double(psi);
          }
        }
        delta[3 * rd + comp] = Scalar(D);
        extra[3 * rd + comp] = Scalar(e);
      }
    }
  }
  // 2. Positions: W = Q delta~, Zw = Q (delta~ - delta) over the 36 arm
  // components (zero where no arm is stretched).
#pragma omp parallel for schedule(static)
  for (int r = 0; r < n_springs; ++r) {
    const int *id = ids_about(r);
    Scalar G[kArmComponents], E[kArmComponents];
    bool stretched = false;
    for (int l = 0; l < kNearestCount; ++l) {
      const int o = id[slot[l].owner_point];
      const std::size_t rd = std::size_t(o) * kArmDirs + slot[l].dir;
      for (int comp = 0; comp < 3; ++comp) {
        const double d = o < 0 ? 0.0 : delta[3 * rd + comp], e = o < 0 ? 0.0 : extra[3 * rd + comp];
        G[3 * l + comp] = Scalar(slot[l].sign * (d + e));
        E[3 * l + comp] = Scalar(slot[l].sign * e);
        stretched = stretched || e != 0;
      }
    }
    Scalar *w = &W[std::size_t(r) * kArmComponents], *z = &Zw[std::size_t(r) * kArmComponents];
    const int q = form_of[r];
    if (q >= 0) {
      const Scalar *Q = &shared[std::size_t(q) * kArmComponents * kArmComponents];
      const Scalar c = form_scale_of[r];
      // Q is symmetric: column j times G[j], a loop the compiler vectorises.
      Scalar acc[kArmComponents] = {}, zacc[kArmComponents] = {};
      for (int j = 0; j < kArmComponents; ++j) {
        const Scalar *col = Q + j * kArmComponents;
        const Scalar g = G[j];
        for (int i = 0; i < kArmComponents; ++i)
          acc[i] += col[i] * g;
      }
      if (stretched)
        for (int j = 0; j < kArmComponents; ++j) {
          const Scalar *col = Q + j * kArmComponents;
          const Scalar e = E[j];
          for (int i = 0; i < kArmComponents; ++i)
            zacc[i] += col[i] * e;
        }
      for (int i = 0; i < kArmComponents; ++i) {
        w[i] = c * acc[i];
        z[i] = c * zacc[i];
      }
      continue;
    }
    std::fill(w, w + kArmComponents, Scalar(0));
    std::fill(z, z + kArmComponents, Scalar(0));
    for (int t = own_ptr[r]; t < own_ptr[r + 1]; ++t) {
      const SpringShape &S = springs[own_spring[t]];
      double dl = 0, ex = 0;
      for (int l = 0; l < S.arms; ++l) {
        const int j = 3 * slot_of[S.a[l].dir][S.a[l].sign > 0];
        for (int comp = 0; comp < 3; ++comp) {
          dl += S.a[l].s[comp] * double(G[j + comp]);
          ex += S.a[l].s[comp] * double(E[j + comp]);
        }
      }
      const double c = own_c[t];
      for (int l = 0; l < S.arms; ++l) {
        const int j = 3 * slot_of[S.a[l].dir][S.a[l].sign > 0];
        for (int comp = 0; comp < 3; ++comp) {
          w[j + comp] += Scalar(c * dl * S.a[l].s[comp]);
          z[j + comp] += Scalar(c * ex * S.a[l].s[comp]);
        }
      }
    }
  }
  // 3. Arm cotangents: Y = the arm's part of W at its two ends (signed), Z of Zw.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < n_cotangents; ++r) {
    const int *id = ids_about(r);
    for (int d = 0; d < kArmDirs; ++d) {
      double Yd[3] = {0, 0, 0}, Zd[3] = {0, 0, 0};
      for (int w = 0; w < 2; ++w) {
        const int l = slot_of[d][w], o = id[w ? 0 : arm[d].end];
        if (o < 0 || o >= n_springs)
          continue;
        const double sg = w ? 1.0 : -1.0;
        for (int comp = 0; comp < 3; ++comp) {
          Yd[comp] += sg * double(W[std::size_t(o) * kArmComponents + 3 * l + comp]);
          Zd[comp] += sg * double(Zw[std::size_t(o) * kArmComponents + 3 * l + comp]);
        }
      }
      for (int comp = 0; comp < 3; ++comp) {
        Y[(std::size_t(r) * kArmDirs + d) * 3 + comp] = Scalar(Yd[comp]);
        Z[(std::size_t(r) * kArmDirs + d) * 3 + comp] = Scalar(Zd[comp]);
      }
    }
  }
  // 4. Sites: f~ - f = -sum_arms Z dDelta/du_t - sum_a psi_a[g_a], with
  // g_a = sum_arms Y dD_a/du_t on the axes stretched at the site.
  const int nc = int(corrected.size());
#pragma omp parallel for schedule(static)
  for (int t = 0; t < nc; ++t) {
    const Position &q = pos[corrected[t]];
    const int *id = ids_about(corrected[t]);
    double f[3] = {0, 0, 0};
    auto cot = [&](const std::vector<Scalar> &V, int o, int d, double w, double *out) {
      if (o < 0 || o >= n_cotangents)
        return;
      for (int comp = 0; comp < 3; ++comp)
        out[comp] += w * V[(std::size_t(o) * kArmDirs + d) * 3 + comp];
    };
    for (int d = 0; d < kArmDirs; ++d) {
      cot(Z, id[arm[d].back], d, -1.0, f);
      cot(Z, id[0], d, 1.0, f);
    }
    const Stretch *st = &site_stretch[3 * t];
    if (st[0].on() || st[1].on() || st[2].on()) {
      double g[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      for (const ArmTerm &T : arm_terms) {
        const int o = id[T.owner_point];
        if (o < 0 || o >= n_cotangents)
          continue;
        const Scalar *y = &Y[(std::size_t(o) * kArmDirs + T.dir) * 3];
        for (int a = 0; a < 3; ++a)
          for (int comp = 0; comp < 3; ++comp)
            g[a][comp] += T.w[a] * double(y[comp]);
      }
      for (int a = 0; a < 3; ++a) {
        if (!st[a].on())
          continue;
        for (int comp = 0; comp < 3; ++comp) {
          Scalar &psi = site_psi[9 * std::size_t(t) + 3 * a + comp];
          psi = Scalar(st[a].b * double(psi) + st[a].c * g[a][comp]);
          f[comp] -= double(psi);
        }
      }
    }
    for (int comp = 0; comp < 3; ++comp)
      next[comp][q.slot] += Scalar(dt2_over_m[t] * f[comp]);
  }
}

template <class Scalar>
PerfectlyMatchedLayer<Scalar>::PerfectlyMatchedLayer(const SiteMedium &med, double dt,
                                                     const PmlProfile &p)
    : L_(med.layout) {
  for (int f = 0; f < 6; ++f)
    if (p.thickness[f] > 0 && p.periodic[f / 2])
      throw std::invalid_argument("PML on a periodic axis");
  if (p.form != PmlForm::Differences)
    springs_ = std::make_unique<StretchedSprings>(med, dt, p);
  else
    build_differences(med, dt, p);
}

template <class Scalar> PerfectlyMatchedLayer<Scalar>::~PerfectlyMatchedLayer() = default;

template <class Scalar> std::size_t PerfectlyMatchedLayer<Scalar>::layer_sites() const {
  return springs_ ? springs_->n_layer : layer_.size();
}
template <class Scalar> std::size_t PerfectlyMatchedLayer<Scalar>::region_sites() const {
  return springs_ ? springs_->pos.size() : region_.size();
}

template <class Scalar> std::vector<Scalar> PerfectlyMatchedLayer<Scalar>::memory() const {
  const std::vector<Scalar> &a = springs_ ? springs_->arm_psi : phi_;
  const std::vector<Scalar> &b = springs_ ? springs_->site_psi : psi_;
  std::vector<Scalar> m(a);
  m.insert(m.end(), b.begin(), b.end());
  return m;
}

template <class Scalar>
void PerfectlyMatchedLayer<Scalar>::set_memory(const std::vector<Scalar> &m) {
  std::vector<Scalar> &a = springs_ ? springs_->arm_psi : phi_;
  std::vector<Scalar> &b = springs_ ? springs_->site_psi : psi_;
  if (m.size() != a.size() + b.size())
    throw std::invalid_argument("PML memory: " + std::to_string(m.size()) +
                                " values; this layer holds " + std::to_string(a.size() + b.size()));
  std::copy(m.begin(), m.begin() + std::ptrdiff_t(a.size()), a.begin());
  std::copy(m.begin() + std::ptrdiff_t(a.size()), m.end(), b.begin());
}

template <class Scalar>
void PerfectlyMatchedLayer<Scalar>::apply(const Scalar *ux, const Scalar *uy, const Scalar *uz,
                                          Scalar *px, Scalar *py, Scalar *pz) {
  if (!springs_) {
    apply_differences(ux, uy, uz, px, py, pz);
    return;
  }
  const Scalar *u[3] = {ux, uy, uz};
  Scalar *next[3] = {px, py, pz};
  springs_->apply(u, next);
}

template class PerfectlyMatchedLayer<float>;
template class PerfectlyMatchedLayer<double>;

} // namespace dlm
