// The octahedral PML's tables (engine/octahedral_pml.hpp), built once on the
// host in double.
#include "dlm/engine/octahedral_pml.hpp"

#include "dlm/core/medium.hpp"
#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

namespace dlm {

namespace {
std::string fmt_need(double need) {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "over this medium a matched layer grows unless it damps the other axes at %.3g "
                "of its own or more, and the octahedral PML holds at most %.3g",
                need, kMultiaxialMax / kMultiaxialMargin);
  return buf;
}

// Per axis, the sites' ranges: the low layer and the site inside it (whose
// holes are damped), the middle, the high layer and the site inside it.
struct Range {
  int lo, hi;
  bool damped;
};

std::array<std::vector<Range>, 3> axis_ranges(const PmlProfile &p, const int np[3]) {
  std::array<std::vector<Range>, 3> ranges;
  for (int a = 0; a < 3; ++a) {
    const int tl = p.periodic[a] ? 0 : p.thickness[2 * a],
              th = p.periodic[a] ? 0 : p.thickness[2 * a + 1];
    const int mid_lo = tl > 0 ? tl + 1 : 0, mid_hi = th > 0 ? np[a] - th - 2 : np[a] - 1;
    if (mid_lo > mid_hi + 1)
      throw PmlUnavailable("the octahedral PML needs its layers on axis " + std::to_string(a) +
                           " apart by at least 2 sites (" + std::to_string(np[a]) + " points, " +
                           std::to_string(tl) + " + " + std::to_string(th) + " in the layers)");
    if (tl > 0)
      ranges[a].push_back({0, tl, true});
    if (mid_lo <= mid_hi)
      ranges[a].push_back({mid_lo, mid_hi, false});
    if (th > 0)
      ranges[a].push_back({np[a] - th - 1, np[a] - 1, true});
  }
  return ranges;
}

int fdiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// The layer's couplings per unit mass, G and B, and whether they fit the
// orthotropic kernels (nothing outside the entries those read).
template <class Scalar>
void fill_couplings(OctahedralPmlTables<Scalar> &t, const OctahedralForm &form, double m) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          t.G[std::size_t((3 * a + b) * 9 + 3 * r + c)] = form.G[a][b](r, c) / m;
  for (int q = 0; q < 3; ++q)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        t.B[std::size_t(9 * q + 3 * r + c)] = form.B[q](r, c) / m;
  {
    double largest = 0, outside = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) {
            const double v = std::abs(t.G[std::size_t((3 * a + b) * 9 + 3 * r + c)]);
            largest = std::max(largest, v);
            if (!octahedral::g_used(true, a, b, r, c))
              outside = std::max(outside, v);
          }
    for (int q = 0; q < 3; ++q)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (!octahedral::b_used(true, r, c))
            outside = std::max(outside, std::abs(t.B[std::size_t(9 * q + 3 * r + c)]));
    t.ortho = outside <= 1e-13 * largest;
  }
}

// Each axis's stretch per coordinate, -2 .. n + 1 (halo included):
// separable profiles, no multi-axial term.
template <class Scalar>
void fill_axis_stretches(OctahedralPmlTables<Scalar> &t, const PmlProfile &p, double dt,
                         const int np[3]) {
  t.bc_stride = std::max({np[0], np[1], np[2]}) + 4;
  t.bc.assign(std::size_t(3 * t.bc_stride * 2), Scalar(0));
  for (int a = 0; a < 3; ++a)
    for (int x = -2; x < np[a] + 2; ++x) {
      const double F = p.periodic[a] ? 0.0 : layer_depth(p, a, np[a], x);
      const Stretch sa = F > 0 ? cfs_stretch(p, std::pow(F, p.power), F, dt) : Stretch{};
      t.bc[std::size_t(2 * (a * t.bc_stride + x + 2))] = Scalar(sa.b);
      t.bc[std::size_t(2 * (a * t.bc_stride + x + 2) + 1)] = Scalar(sa.c);
    }
}

// A multi-axial box: the stretch of each axis over the box's own axes' depths.
template <class Scalar>
void fill_box_stretches(OctahedralPmlTables<Scalar> &t, OctahedralBox &b, const Range &rx,
                        const Range &ry, const Range &rz, const PmlProfile &p, const int np[3],
                        double ratio, double dt) {
  const Range *own_range[3] = {&rx, &ry, &rz};
  int count[3] = {1, 1, 1};
  b.mcount = 1;
  for (int c = 2; c >= 0; --c)
    if (b.own & (1 << c)) {
      b.mlo[c] = own_range[c]->lo - 2; // holes reach one beyond the sites; one more
      count[c] = own_range[c]->hi + 2 - b.mlo[c] + 1;
      b.mst[c] = b.mcount;
      b.mcount *= count[c];
    }
  b.mt = long(t.bc.size());
  t.bc.resize(t.bc.size() + std::size_t(6 * b.mcount));
  for (int x = 0; x < count[0]; ++x)
    for (int y = 0; y < count[1]; ++y)
      for (int z = 0; z < count[2]; ++z) {
        const int at[3] = {x, y, z};
        double depth[3] = {0, 0, 0};
        long idx = 0;
        for (int c = 0; c < 3; ++c)
          if (b.own & (1 << c)) {
            depth[c] = layer_depth(p, c, np[c], b.mlo[c] + at[c]);
            idx += long(at[c]) * b.mst[c];
          }
        for (int a = 0; a < 3; ++a) {
          const Stretch sa = multiaxial_stretch(p, depth, a, ratio, dt);
          t.bc[std::size_t(b.mt + 2 * (a * b.mcount + idx))] = Scalar(sa.b);
          t.bc[std::size_t(b.mt + 2 * (a * b.mcount + idx) + 1)] = Scalar(sa.c);
        }
      }
}

// The box of one range per axis (none if no range is damped): its sizes,
// its parts of the tables' memory, and the portable family's rows.
template <class Scalar>
void add_box(OctahedralPmlTables<Scalar> &t, const Range &rx, const Range &ry, const Range &rz,
             const PmlProfile &p, const int np[3], double ratio, double dt) {
  const bool multi = ratio > 0;
  OctahedralBox b;
  b.own = (rx.damped ? 1 : 0) | (ry.damped ? 2 : 0) | (rz.damped ? 4 : 0);
  if (b.own == 0)
    return;
  b.mask = multi ? 7 : b.own;
  b.multi = multi ? 16 : 0;
  b.i0 = rx.lo;
  b.i1 = rx.hi;
  b.j0 = ry.lo;
  b.j1 = ry.hi;
  for (int par = 0; par < 2; ++par) {
    // sites k = 2 (m - 1) + par in [k0, k1]; holes q.k in [k0 - 1, k1 + 1]
    // at their site q - e_z, k = q.k - 1 = 2 (m - 1) + par.
    b.ms[par][0] = -fdiv(-(rz.lo - par), 2) + 1;
    b.ms[par][1] = fdiv(rz.hi - par, 2) + 1;
    b.mh[par][0] = -fdiv(-(rz.lo - 2 - par), 2) + 1;
    b.mh[par][1] = fdiv(rz.hi - par, 2) + 1;
  }
  b.m0 = std::min(b.ms[0][0], b.ms[1][0]);
  b.nm = std::max(b.ms[0][1], b.ms[1][1]) - b.m0 + 1;
  b.nj = b.j1 - b.j0 + 1;
  b.hm0 = std::min(b.mh[0][0], b.mh[1][0]);
  b.hm = std::max(b.mh[0][1], b.mh[1][1]) - b.hm0 + 1;
  b.hj = b.nj + 2;
  const bool lines = OctahedralBox::by_lines(b.mask);
  // The host family's planes: across the longer of i and j (a box by
  // lines runs its lines along that axis).
  const int di = b.i1 - b.i0, dj = b.j1 - b.j0;
  b.stream = lines ? di > dj : di < dj;
  const int ni = b.i1 - b.i0 + 1;
  auto even = [](int n) { return 2 * ((n + 1) / 2); }; // lines' halves padded to even
  const bool pad_i = lines && b.stream, pad_j = lines && !b.stream;
  b.n_site = long(pad_i ? even(ni) : ni) * b.nm * (pad_j ? even(b.nj) : b.nj);
  b.n_hole = long(pad_i ? even(ni + 2) : ni + 2) * b.hm * (pad_j ? even(b.hj) : b.hj);
  const int axes = (b.mask & 1) + ((b.mask >> 1) & 1) + ((b.mask >> 2) & 1);
  b.site_mem = t.site_mem;
  b.hole_mem = t.hole_mem;
  b.wz = t.wz;
  t.site_mem += 9L * axes * b.n_site;
  t.hole_mem += 9L * axes * b.n_hole;
  t.wz += long(OctahedralBox::hole_values(b.mask)) * b.n_hole;
  b.ring_plane = b.hm * (b.stream ? (pad_i ? even(ni + 2) : ni + 2) : pad_j ? even(b.hj) : b.hj);
  b.ring = t.ring;
  t.ring += 4L * b.ring_plane * OctahedralBox::hole_values(b.mask);
  if (lines) { // the slab the lines of holes read
    b.sI = b.i1 - b.i0 + 5;
    b.sJ = b.j1 - b.j0 + 5;
    b.sM = b.hm + 1;
    b.n_slab = 4L * b.sM * even(b.stream ? b.sI : b.sJ); // a ring of 4 planes
    b.slab = t.slab;
    t.slab += 3 * b.n_slab;
  }
  if (multi)
    fill_box_stretches(t, b, rx, ry, rz, p, np, ratio, dt);
  const int id = int(t.boxes.size());
  t.boxes.push_back(b);
  // The portable family's rows, in the order of the box's memory.
  auto rows = [&](std::vector<int> &out, int h) {
    for (int u = 0; u <= (b.stream ? dj : di) + 2 * h; ++u)
      for (int v = 0; v <= (b.stream ? di : dj) + 2 * h; ++v)
        out.insert(out.end(), {id, b.i0 - h + (b.stream ? v : u), b.j0 - h + (b.stream ? u : v)});
  };
  rows(t.hole_rows, 1);
  rows(t.site_rows, 0);
}

} // namespace

template <class Scalar>
OctahedralPmlTables<Scalar> build_octahedral_pml(const SiteMedium &med, double dt,
                                                 const PmlProfile &p) {
  if (p.window)
    throw PmlUnavailable("the octahedral PML runs in one process only");
  if (p.free_surface)
    throw PmlUnavailable("the octahedral PML does not run under a free surface yet");
  if (med.rep != Representation::Uniform)
    throw PmlUnavailable("the octahedral PML needs one uniform medium over the grid");
  OctahedralPmlTables<Scalar> t;
  const FccLayout &L = med.layout;
  t.L = L;
  const Stencil st = build_stencil(SpringSet(med.spacing), med.table[0]);
  const double m = med.table_mass[0];
  const OctahedralForm form = octahedral_form(st);
  // The multi-axial ratio: the least that holds every mode of the lattice
  // (matched_layer_stability), with a margin, where p.multiaxial asks for it.
  const MatchedLayerStability held = matched_layer_stability(form);
  t.need = held.ratio();
  double ratio = p.multiaxial;
  if (ratio == kMultiaxialFromMedium) {
    ratio = held.layer_ratio();
    if (ratio < 0)
      throw PmlUnavailable(fmt_need(t.need));
  } else if (!p.anisotropic && ratio < t.need && t.need > kSeparableNeed)
    throw PmlUnavailable(fmt_need(t.need) + " (the layer asked for " + std::to_string(ratio) + ")");
  t.multiaxial = ratio;
  fill_couplings(t, form, m);
  t.dt2 = dt * dt;
  const auto &nbr = octahedral_neighbours();
  for (int par = 0; par < 2; ++par)
    for (int q = 0; q < kOctahedralNear; ++q)
      t.hole_off[par][q] =
          L.offset(nbr[std::size_t(q)][0], nbr[std::size_t(q)][1], nbr[std::size_t(q)][2] + 1, par);

  const int np[3] = {L.nx, L.ny, L.nz};
  fill_axis_stretches(t, p, dt, np);
  const std::array<std::vector<Range>, 3> ranges = axis_ranges(p, np);
  for (const Range &rx : ranges[0])
    for (const Range &ry : ranges[1])
      for (const Range &rz : ranges[2])
        add_box(t, rx, ry, rz, p, np, ratio, dt);
  // The host family's teams take the largest boxes first.
  for (int id = 0; id < int(t.boxes.size()); ++id)
    t.host_order.push_back(id);
  std::stable_sort(t.host_order.begin(), t.host_order.end(), [&t](int x, int y) {
    return t.boxes[std::size_t(x)].n_site > t.boxes[std::size_t(y)].n_site;
  });
  return t;
}

template OctahedralPmlTables<float> build_octahedral_pml(const SiteMedium &, double,
                                                         const PmlProfile &);
template OctahedralPmlTables<double> build_octahedral_pml(const SiteMedium &, double,
                                                          const PmlProfile &);

} // namespace dlm
