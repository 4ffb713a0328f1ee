#include "dlm/engine/perfectly_matched.hpp"

#include "dlm/core/medium.hpp"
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

double PmlProfile::damping_for(double R, double v, int T, double a, double power) {
  // int_0^L d0 (x/L)^n dx = d0 L / (n + 1); two-way amplitude exp(-2 d0 L / ((n + 1) v)) = R.
  return (power + 1) * v * std::log(1.0 / R) / (2.0 * T * a);
}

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

Stretch cfs_stretch(const PmlProfile &p, double f2, double F, double dt) {
  Stretch s;
  const double d = p.d0 * f2, al = p.alpha_max * (1 - F + p.alpha_floor * F);
  const double b = std::exp(-(d + al) * dt);
  s.b = float(b);
  s.c = float(d + al > 0 ? d / (d + al) * (b - 1) : 0.0);
  return s;
}

Stretch multiaxial_stretch(const PmlProfile &p, const double depth[3], int ax, double ratio,
                           double dt) {
  double F = depth[ax], f2 = std::pow(F, p.power);
  for (int b = 0; b < 3; ++b)
    if (b != ax && ratio > 0) {
      f2 += ratio * std::pow(depth[b], p.power);
      F = std::max(F, depth[b]);
    }
  return F > 0 ? cfs_stretch(p, f2, F, dt) : Stretch{};
}

// ---------------------------------------------------------------------------
// The Springs form.
namespace {

// The 6 arm directions (perfectly_matched.hpp, kArmDirs).
constexpr int kArmDir[kArmDirs][3] = {{1, 1, 0},  {1, -1, 0}, {1, 0, 1},
                                      {1, 0, -1}, {0, 1, 1},  {0, 1, -1}};

template <class Scalar> struct LayerBuilder {
  FccLayout L; // the medium's and the displacement's (the window's in a decomposed run)
  std::array<bool, 3> periodic{};
  int n[3] = {0, 0, 0};   // the whole grid's points
  int off[3] = {0, 0, 0}; // the grid coordinates of L's point 0
  bool split[3] = {false, false, false};
  FccLayout own;                    // the engine's layout
  int own_origin[3] = {0, 0, 0};    // its point 0 in the grid
  static constexpr int kMargin = 3; // positions beyond a rigid face that hold arms and springs
  int lo[3] = {0, 0, 0}, ext[3] = {0, 0, 0};
  std::vector<int> id_of; // extended box point -> position id, or -1

  // Positions, by band (distance in sites from the layer), nearest first.
  struct Position {
    int c[3];
    int slot; // padded slot if a grid site, else -1
    int band;
    int own_slot; // slot in the engine's fields if a site of its box, else -1
  };
  std::vector<Position> pos;
  int n_arms = 0, n_springs = 0, n_cotangents = 0, n_corrected = 0; // prefixes of pos
  std::vector<int> corrected;                                       // grid positions, band <= 3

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

  // Per position with arms: stretches [dir][p or q].
  std::vector<Stretch> arm_stretch;
  std::vector<char> arms_stretched; // per position: any of its arms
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
  // Per corrected site: the outer stretch per axis; dt^2 / m.
  std::vector<Stretch> site_stretch;
  std::vector<double> dt2_over_m;
  std::vector<double> layer_medium; // the positive form's medium (PmlTables::layer_medium)

  // A split periodic axis is not wrapped: the window holds the images.
  int wrap(int a, int c) const {
    if (periodic[a] && !split[a])
      c += c < 0 ? n[a] : (c >= n[a] ? -n[a] : 0);
    return c;
  }
  // L's slot of grid point c (wrapped), or -1 beyond L's halo.
  int local_slot(const int c[3]) const {
    const int i = c[0] - off[0], j = c[1] - off[1];
    if (i < -2 || i >= L.nx + 2 || j < -2 || j >= L.ny + 2 || c[2] < -2 || c[2] >= L.nz + 2)
      return -1;
    return L.index(i, j, FccLayout::m_of(c[2]));
  }
  // The 19 sites of the stencil about a position (0: itself, 1 + stencil_index):
  // every point a pass reads is one of them. Per position, once: their padded
  // slots (-1 outside the grid) and, for positions with springs, their ids.
  static constexpr int kPoints = kPmlPoints;
  std::vector<int> near_slot, near_id;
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
  // (Beyond a window's halo, -1 too: only positions at the window's edge
  // read there, and no site of the box reads them.)
  int slot_at(const int c0[3], const int d[3]) const {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = wrap(a, c0[a] + d[a]);
      if (!(periodic[a] && split[a]) && (c[a] < 0 || c[a] >= n[a]))
        return -1;
    }
    return local_slot(c);
  }
  // Padded slot (halo included) of a point within the grid's padded
  // arrays, or -1 (a window's medium reaches further: not read there).
  int padded_slot(const int c0[3], const int d[3]) const {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = wrap(a, c0[a] + d[a]);
      if (!(periodic[a] && split[a]) && (c[a] < -2 || c[a] >= n[a] + 2))
        return -1;
    }
    return local_slot(c);
  }

  const SiteMedium &med;
  const PmlProfile &p;
  const double dt;
  int side = 0; // the thickest side layer (the free surface's multi-axial band)

  // The builder's steps, in the constructor's order.
  struct RowForms; // per position with springs: its positive form's class and scale
  Stretch stretch(int ax, const double x[3]) const;
  int band(const int c[3]) const;
  void place_positions();
  void shape_arms();
  static int dir_of(const Offset &r, int &sign);
  void add_lattice_springs(const SpringSet &set);
  RowForms positive_forms(const SpringSet &set);
  void slot_arms();
  void stretch_arms();
  void coefficient_row(int r, const RowForms &rows, const std::vector<std::uint8_t> &present,
                       std::vector<double> &cw) const;
  void share_coefficients(const RowForms &rows);
  void shared_matrices(const std::vector<std::vector<double>> &shared_rows);
  void stretch_sites();

  LayerBuilder(const SiteMedium &med, double dt, const PmlProfile &p);
  PmlTables<Scalar> tables();
};

// Per position with springs (positive form): its medium class (-1: none),
// the medium's scale, and whether it is on or above the free surface.
template <class Scalar> struct LayerBuilder<Scalar>::RowForms {
  std::vector<int> form_class;
  std::vector<double> form_scale;
  std::vector<char> surface_row;
};

template <class Scalar>
LayerBuilder<Scalar>::LayerBuilder(const SiteMedium &med, double dt, const PmlProfile &p)
    : L(med.layout), periodic(p.periodic), own(med.layout), med(med), p(p), dt(dt) {
  n[0] = L.nx;
  n[1] = L.ny;
  n[2] = L.nz;
  if (p.window) {
    const PmlWindow &w = *p.window;
    for (int a = 0; a < 3; ++a) {
      n[a] = w.grid[a];
      off[a] = w.window.origin[a];
      own_origin[a] = w.own.origin[a];
      split[a] = w.split(a);
      if (w.window.points[a] != (a == 0 ? L.nx : a == 1 ? L.ny : L.nz))
        throw std::logic_error("PML: the window's medium is not the window's size");
    }
    own = FccLayout(w.own.points[0], w.own.points[1], w.own.points[2]);
  }
  for (int f = 0; f < 4; ++f)
    side = std::max(side, p.thickness[f]);
  place_positions();
  shape_arms();
  const SpringSet set(med.spacing);
  add_lattice_springs(set);
  const RowForms rows = positive_forms(set);
  slot_arms();
  stretch_arms();
  share_coefficients(rows);
  stretch_sites();
}

// Multi-axial (M-PML, Meza-Fajardo & Papageorgiou 2008): a layer of one
// axis also damps the other two, at `multiaxial` of its own damping.
// Under a free surface, within a side layer's thickness of it, the ratio
// is at least surface_multiaxial: tilted VTI's layers blew up there within
// 400 steps at 0.05 (perf/RESULTS.md, "Echoes in anisotropic media, and a
// weak sponge beside the PML"; near-surface M-PML: Zeng et al. 2011).
template <class Scalar> Stretch LayerBuilder<Scalar>::stretch(int ax, const double x[3]) const {
  const double ratio =
      p.free_surface && x[2] < side ? std::max(p.multiaxial, p.surface_multiaxial) : p.multiaxial;
  const double depth[3] = {layer_depth(p, 0, n[0], x[0]), layer_depth(p, 1, n[1], x[1]),
                           layer_depth(p, 2, n[2], x[2])};
  return multiaxial_stretch(p, depth, ax, ratio, dt);
}

// Distance in sites from a layer (0 inside one), along the layered axes.
template <class Scalar> int LayerBuilder<Scalar>::band(const int c[3]) const {
  int b = 1 << 20;
  for (int ax = 0; ax < 3; ++ax) {
    const int tl = p.thickness[2 * ax], th = p.thickness[2 * ax + 1];
    if (tl > 0)
      b = std::min(b, std::max(0, c[ax] - (tl - 1)));
    if (th > 0)
      b = std::min(b, std::max(0, (n[ax] - th) - c[ax]));
  }
  return b;
}

template <class Scalar> void LayerBuilder<Scalar>::place_positions() {
  // How far from a layer (band 0) each pass reaches: a site's stretched axes
  // read Y at arm owners up to 2 away, which read W at pivots up to 3 away,
  // which read arm differences up to 4 away (their X sites: 6). The extra
  // parts (E, Zw, Z) are zero beyond bands 1, 2 and 3, and so is f~ - f
  // beyond band 3. Nothing beyond is computed.
  constexpr int kArmBand = 4, kSpringBand = 3, kCotangentBand = 3, kCorrectedBand = 3;
  for (int a = 0; a < 3; ++a) {
    lo[a] = periodic[a] ? 0 : -kMargin;
    ext[a] = periodic[a] ? n[a] : n[a] + 2 * kMargin;
    if (split[a]) {
      // Only the window's positions: those whose passes feed the box's sites.
      int first = off[a], end = off[a] + (a == 0 ? L.nx : L.ny);
      if (!periodic[a]) {
        first = std::max(first, lo[a]);
        end = std::min(end, lo[a] + ext[a]);
      }
      lo[a] = first;
      ext[a] = end - first;
    }
  }
  id_of.assign(std::size_t(ext[0]) * ext[1] * ext[2], -1);
  for (int i = lo[0]; i < lo[0] + ext[0]; ++i)
    for (int j = lo[1]; j < lo[1] + ext[1]; ++j)
      for (int k = lo[2]; k < lo[2] + ext[2]; ++k) {
        if (((i + j + k) & 1) != 0)
          continue;
        Position q{{i, j, k}, -1, 0, -1};
        q.band = band(q.c);
        if (q.band > kArmBand)
          continue;
        const int zero[3] = {0, 0, 0};
        q.slot = slot_at(q.c, zero);
        const int oi = i - own_origin[0], oj = j - own_origin[1];
        if (q.slot >= 0 && oi >= 0 && oi < own.nx && oj >= 0 && oj < own.ny)
          q.own_slot = own.index(oi, oj, FccLayout::m_of(k));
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
    if (pos[r].own_slot >= 0)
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
}

template <class Scalar> void LayerBuilder<Scalar>::shape_arms() {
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
}

template <class Scalar> int LayerBuilder<Scalar>::dir_of(const Offset &r, int &sign) {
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
}

template <class Scalar> void LayerBuilder<Scalar>::add_lattice_springs(const SpringSet &set) {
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
}

// The positive form (PositiveSprings): each position with springs takes
// the 36 eigenvector springs of its medium's positive per-site form
// Q' = Q + N instead of the lattice's springs. On and above a free surface
// the positions keep the lattice's cut and weighted springs and add the
// null form N alone (group -2), its arms above the surface seeing u = 0:
// the sum of N over all positions of a field extended by zero is zero, so
// the forms still add up to the lattice exactly and nothing is left bare.
// One medium only, checked below.
template <class Scalar>
typename LayerBuilder<Scalar>::RowForms LayerBuilder<Scalar>::positive_forms(const SpringSet &set) {
  RowForms rows;
  rows.form_class.assign(std::size_t(n_springs), -1);
  rows.form_scale.assign(std::size_t(n_springs), 0.0);
  rows.surface_row.assign(std::size_t(n_springs), 0);
  if (p.form != PmlForm::PositiveSprings)
    return rows;
  std::vector<Coefficients> units;
  double form_scale_first = 0;
  for (int r = 0; r < n_springs; ++r) {
    // Above a free surface the medium is the one below it.
    int below[3] = {pos[r].c[0], pos[r].c[1], pos[r].c[2]};
    if (p.free_surface) {
      rows.surface_row[std::size_t(r)] = below[2] <= 0;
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
      // Anisotropic layers only where asked for (tests): a scene's Igel
      // (Voigt order) layer grew after 11 000 steps, though the stability
      // box decays over 100 000 (perf/RESULTS.md, "The PML in a long scene").
      // (1e-6: the tensor is rebuilt from normalised spring coefficients.)
      if (!p.anisotropic && !is_isotropic(StiffnessInversion(med.spacing).reconstruct(u), 1e-6))
        throw PmlUnavailable(
            "the PML runs over an isotropic medium in its layers only in this version, and "
            "this one is anisotropic (over Igel's medium a scene's layer grew after 11 000 "
            "steps)");
      form_scale_first = norm;
      cls = int(units.size());
      units.push_back(u);
      for (double x : u)
        layer_medium.push_back(x * norm);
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
    rows.form_class[std::size_t(r)] = cls;
    rows.form_scale[std::size_t(r)] = norm;
  }
  return rows;
}

template <class Scalar> void LayerBuilder<Scalar>::slot_arms() {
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
}

template <class Scalar> void LayerBuilder<Scalar>::stretch_arms() {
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
  arms_stretched.assign(std::size_t(n_arms), 0);
  for (std::size_t x = 0; x < arm_stretch.size(); ++x)
    if (arm_stretch[x].on())
      arms_stretched[x / (2 * kArmDirs)] = 1;
}

// Spring coefficients (the heterogeneity rule) and free-surface weights,
// for the springs the lattice has: those with a site in the grid; one
// position's row at a time.
template <class Scalar>
void LayerBuilder<Scalar>::coefficient_row(int r, const RowForms &rows,
                                           const std::vector<std::uint8_t> &present,
                                           std::vector<double> &cw) const {
  const int ns = int(springs.size());
  std::fill(cw.begin(), cw.end(), 0.0);
  bool eigen_touches = slot_at(pos[r].c, kZero) >= 0;
  for (int l = 0; l < kNearestCount; ++l)
    eigen_touches = eigen_touches || slot_at(pos[r].c, nearest_offsets()[l].data()) >= 0;
  for (int k = 0; k < ns; ++k) {
    const SpringShape &S = springs[k];
    if (S.group < 0) {
      // All 12 arms: it belongs to the lattice if the pivot or an arm's end
      // is a grid site.
      if (S.form != rows.form_class[std::size_t(r)] || (S.group == -2) != bool(rows.surface_row[r]))
        continue;
      if (eigen_touches)
        cw[k] = rows.form_scale[std::size_t(r)] * S.c;
      continue;
    }
    if (rows.form_class[std::size_t(r)] >= 0 && !rows.surface_row[std::size_t(r)])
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
}

template <class Scalar> void LayerBuilder<Scalar>::share_coefficients(const RowForms &rows) {
  const int ns = int(springs.size());
  std::vector<std::uint8_t> present;
  if (p.free_surface) {
    present.resize(L.padded_size());
    for (std::size_t s = 0; s < present.size(); ++s)
      present[s] = surface_code(L, s);
  }
  std::vector<double> cw(springs.size());
  // Rows that are scalings of one another share a matrix, up to kMostShared;
  // the rest keep their springs.
  std::vector<std::vector<double>> shared_rows;
  form_of.assign(std::size_t(n_springs), -1);
  form_scale_of.assign(std::size_t(n_springs), Scalar(0));
  own_ptr.assign(1, 0);
  std::vector<double> unit(springs.size());
  for (int r = 0; r < n_springs; ++r) {
    coefficient_row(r, rows, present, cw);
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
  shared_matrices(shared_rows);
}

template <class Scalar>
void LayerBuilder<Scalar>::shared_matrices(const std::vector<std::vector<double>> &shared_rows) {
  const int ns = int(springs.size());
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
}

template <class Scalar> void LayerBuilder<Scalar>::stretch_sites() {
  site_stretch.resize(corrected.size() * 3);
  for (std::size_t t = 0; t < corrected.size(); ++t) {
    const Position &q = pos[corrected[t]];
    const double at[3] = {double(q.c[0]), double(q.c[1]), double(q.c[2])};
    for (int a = 0; a < 3; ++a)
      site_stretch[3 * t + a] = stretch(a, at);
    double m = med.mass_at(std::size_t(q.slot));
    if (p.free_surface && q.c[2] == 0)
      m *= 0.5;
    dt2_over_m.push_back(dt * dt / m);
  }
}

template <class Scalar> PmlTables<Scalar> LayerBuilder<Scalar>::tables() {
  PmlTables<Scalar> t;
  PmlGeometry &g = t.geometry;
  for (int d = 0; d < kArmDirs; ++d) {
    g.end[d] = arm[d].end;
    g.back[d] = arm[d].back;
    for (int m = 0; m < 8; ++m)
      g.xp[d][m] = arm[d].xp[m];
    g.slot_of[d][0] = slot_of[d][0];
    g.slot_of[d][1] = slot_of[d][1];
  }
  for (int l = 0; l < kNearestCount; ++l) {
    g.owner_point[l] = slot[l].owner_point;
    g.dir[l] = slot[l].dir;
    g.sign[l] = slot[l].sign;
  }
  t.n_arms = n_arms;
  t.n_springs = n_springs;
  t.n_cotangents = n_cotangents;
  t.near_slot = std::move(near_slot);
  t.near_id = std::move(near_id);
  t.arms_stretched = std::move(arms_stretched);
  for (const Stretch &st : arm_stretch) {
    t.arm_b.push_back(st.b);
    t.arm_c.push_back(st.c);
  }
  t.shared = std::move(shared);
  t.form_of = std::move(form_of);
  t.form_scale_of = std::move(form_scale_of);
  t.own_ptr = std::move(own_ptr);
  t.own_c = std::move(own_c);
  // The own springs' shapes, as slots (only those some row uses).
  std::vector<int> packed(springs.size(), -1);
  for (int k : own_spring) {
    if (packed[std::size_t(k)] < 0) {
      packed[std::size_t(k)] = int(t.springs.size());
      const SpringShape &S = springs[std::size_t(k)];
      PmlSpring P{};
      P.arms = S.arms;
      for (int l = 0; l < S.arms; ++l) {
        P.j[l] = 3 * slot_of[S.a[l].dir][S.a[l].sign > 0];
        for (int a = 0; a < 3; ++a)
          P.s[l][a] = S.a[l].s[a];
      }
      t.springs.push_back(P);
    }
    t.own_spring.push_back(packed[std::size_t(k)]);
  }
  for (const ArmTerm &T : arm_terms)
    t.arm_terms.push_back({T.dir, T.owner_point, {T.w[0], T.w[1], T.w[2]}});
  t.corrected = corrected;
  for (int r : corrected)
    t.corrected_slot.push_back(pos[std::size_t(r)].own_slot);
  for (const Stretch &st : site_stretch) {
    t.site_b.push_back(st.b);
    t.site_c.push_back(st.c);
  }
  t.dt2_over_m = std::move(dt2_over_m);
  t.layer_medium = std::move(layer_medium);
  for (const Position &q : pos) {
    t.arm_key.push_back({q.band, q.c[0], q.c[1], q.c[2]});
    bool owned = true;
    for (int a = 0; a < 2; ++a) {
      int c = q.c[a];
      if (!periodic[a])
        c = std::clamp(c, 0, n[a] - 1); // beyond a rigid face: the face's box
      owned = owned && c >= own_origin[a] && c < own_origin[a] + (a == 0 ? own.nx : own.ny);
    }
    t.arm_owned.push_back(owned);
  }
  return t;
}
} // namespace

template <class Scalar>
PmlTables<Scalar> build_pml(const SiteMedium &med, double dt, const PmlProfile &p) {
  for (int f = 0; f < 6; ++f)
    if (p.thickness[f] > 0 && p.periodic[f / 2])
      throw std::invalid_argument("PML on a periodic axis");
  if (p.window && p.form != PmlForm::PositiveSprings)
    throw PmlUnavailable("the PML's \"springs\" form runs in one process only");
  if (p.window)
    for (int a = 0; a < 2; ++a)
      if (p.window->split(a) && p.window->own.points[a] < kPmlReach)
        throw PmlUnavailable("a decomposed PML needs boxes of at least " +
                             std::to_string(kPmlReach) + " points along a split axis, and " +
                             "one here has " + std::to_string(p.window->own.points[a]));
  return LayerBuilder<Scalar>(med, dt, p).tables();
}

template PmlTables<float> build_pml(const SiteMedium &, double, const PmlProfile &);
template PmlTables<double> build_pml(const SiteMedium &, double, const PmlProfile &);

} // namespace dlm
