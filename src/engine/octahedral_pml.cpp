// The octahedral PML's tables (engine/octahedral_pml.hpp), built once on the
// host in double.
#include "dlm/engine/octahedral_pml.hpp"

#include "dlm/lattice/octahedral_form.hpp"
#include "dlm/lattice/springs.hpp"
#include "dlm/lattice/stiffness.hpp"

#include <algorithm>
#include <cmath>

namespace dlm {

namespace {
// C (Voigt order) is isotropic: C11 = C22 = C33, C12 = C13 = C23,
// C44 = C55 = C66 = (C11 - C12) / 2, nothing else.
bool is_isotropic(const Mat6 &C) {
  const double tol = 1e-9 * C.cwiseAbs().maxCoeff();
  const double c11 = C(0, 0), c12 = C(0, 1), c44 = 0.5 * (c11 - c12);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double want = 0;
      if (i < 3 && j < 3)
        want = i == j ? c11 : c12;
      else if (i == j)
        want = c44;
      if (std::abs(C(i, j) - want) > tol)
        return false;
    }
  return true;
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
  if (!p.anisotropic && !is_isotropic(StiffnessInversion(med.spacing).reconstruct(med.table[0])))
    throw PmlUnavailable("the octahedral PML is offered over isotropic media only (over Igel's "
                         "triclinic medium it grows without multi-axial damping)");
  OctahedralPmlTables<Scalar> t;
  const FccLayout &L = med.layout;
  t.L = L;
  const Stencil st = build_stencil(SpringSet(med.spacing), med.table[0]);
  const double m = med.table_mass[0];
  const OctahedralForm form = octahedral_form(st);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          t.G[std::size_t((3 * a + b) * 9 + 3 * r + c)] = form.G[a][b](r, c) / m;
  for (int q = 0; q < 3; ++q)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        t.B[std::size_t(9 * q + 3 * r + c)] = form.B[q](r, c) / m;
  for (int n = 0; n < kStencilCount; ++n)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        t.K[std::size_t(9 * n + 3 * r + c)] = st.neighbour[std::size_t(n)](r, c) / m;

  // Each axis's own layer depth per coordinate, -2 .. n + 1 (halo included).
  const int np[3] = {L.nx, L.ny, L.nz};
  std::array<std::vector<double>, 3> depth;
  for (int a = 0; a < 3; ++a) {
    depth[a].assign(std::size_t(np[a] + 4), 0.0);
    for (int x = -2; x < np[a] + 2; ++x)
      depth[a][std::size_t(x + 2)] = p.periodic[a] ? 0.0 : layer_depth(p, a, np[a], x);
  }
  auto F = [&](int a, int x) {
    return x >= -2 && x < np[a] + 2 ? depth[a][std::size_t(x + 2)] : 1.0;
  };
  // Axis b's stretch at point c: its own layer's damping plus, with
  // multi-axial damping (M-PML), `multiaxial` times the other axes' layers';
  // the CFS shift follows its own depth, else the deepest other one.
  auto stretch = [&](const int c[3], int b) {
    double d2 = std::pow(F(b, c[b]), p.power), Fs = F(b, c[b]), other = 0;
    for (int a = 0; a < 3; ++a)
      if (a != b) {
        other += std::pow(F(a, c[a]), p.power);
        if (Fs == 0)
          Fs = std::max(Fs, F(a, c[a]));
      }
    d2 += p.multiaxial * other;
    return d2 > 0 ? cfs_stretch(p, d2, Fs, dt) : Stretch{};
  };
  auto damped = [&](int a, int x) { return F(a, x) > 0; };
  const auto &nbr = octahedral_neighbours();
  for (int par = 0; par < 2; ++par)
    for (int q = 0; q < kOctahedralNear; ++q)
      t.hole_off[par][q] =
          L.offset(nbr[std::size_t(q)][0], nbr[std::size_t(q)][1], nbr[std::size_t(q)][2] + 1, par);
  // Sites whose force the stretch changes: damped themselves, or beside a
  // damped hole (each hole is one step away on every axis).
  std::vector<int> hole_id(L.padded_size(), -1);
  std::vector<std::array<int, 3>> site_c;
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int mm = 1; mm <= L.nz / 2; ++mm) {
        const int c[3] = {i, j, FccLayout::k_of(i, j, mm)};
        bool in = false;
        for (int a = 0; a < 3 && !in; ++a)
          in = damped(a, c[a] - 1) || damped(a, c[a]) || damped(a, c[a] + 1);
        if (!in)
          continue;
        site_c.push_back({c[0], c[1], c[2]});
        for (const Offset &o : nbr) {
          const int q[3] = {c[0] + o[0], c[1] + o[1], c[2] + o[2]};
          hole_id[std::size_t(L.index(q[0], q[1], FccLayout::m_of(q[2] - 1)))] = 0;
        }
      }
  // Holes in slot order of their reference site q - e_z.
  for (std::size_t s = 0; s < hole_id.size(); ++s) {
    if (hole_id[s] < 0)
      continue;
    hole_id[s] = int(t.hole_ref.size());
    int i, j, mm;
    L.site_of(s, i, j, mm);
    const int q[3] = {i, j, FccLayout::k_of(i, j, mm) + 1};
    t.hole_ref.push_back(2 * int(s) + FccLayout::parity(i, j));
    for (int a = 0; a < 3; ++a) {
      const Stretch st_a = stretch(q, a);
      t.hole_mem.push_back(st_a.on() ? t.hole_blocks++ : -1);
      t.hole_b.push_back(Scalar(st_a.b));
      t.hole_c.push_back(Scalar(st_a.c));
    }
  }
  for (const auto &c : site_c) {
    const int s = L.index(c[0], c[1], FccLayout::m_of(c[2]));
    t.site_slot.push_back(2 * s + FccLayout::parity(c[0], c[1]));
    for (const Offset &o : nbr)
      t.site_near.push_back(hole_id[std::size_t(
          L.index(c[0] + o[0], c[1] + o[1], FccLayout::m_of(c[2] + o[2] - 1)))]);
    const int ci[3] = {c[0], c[1], c[2]};
    for (int a = 0; a < 3; ++a) {
      const Stretch st_a = stretch(ci, a);
      t.site_mem.push_back(st_a.on() ? t.site_blocks++ : -1);
      t.site_b.push_back(Scalar(st_a.b));
      t.site_c.push_back(Scalar(st_a.c));
    }
    t.dt2.push_back(dt * dt);
  }
  return t;
}

template OctahedralPmlTables<float> build_octahedral_pml(const SiteMedium &, double,
                                                         const PmlProfile &);
template OctahedralPmlTables<double> build_octahedral_pml(const SiteMedium &, double,
                                                          const PmlProfile &);

} // namespace dlm
