#include "dlm/medium/scene_medium.hpp"

#include "dlm/io/model_file.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/medium/cell_media.hpp"
#include "dlm/scene/thrust_fold.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace dlm {

bool region_contains(const RegionSpec &r, const std::array<double, 3> &x) {
  switch (r.shape) {
  case RegionSpec::Shape::Everywhere:
    return true;
  case RegionSpec::Shape::Box:
    return x[0] >= r.min[0] && x[0] <= r.max[0] && x[1] >= r.min[1] && x[1] <= r.max[1] &&
           x[2] >= r.min[2] && x[2] <= r.max[2];
  case RegionSpec::Shape::Layer:
    return x[2] >= r.z_top && x[2] <= r.z_bottom;
  }
  return false;
}

namespace {

template <class F> void for_padded(const FccLayout &L, F &&f) {
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.ny; ++j)
      for (int m = 1; m <= L.nz / 2; ++m)
        f(i, j, FccLayout::k_of(i, j, m), std::size_t(L.index(i, j, m)));
}

} // namespace

SceneMedium build_scene_medium(const Scene &scene) {
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  SceneMedium out;
  SiteMedium &med = out.sites;
  med.spacing = a;
  med.layout = FccLayout(g.points[0], g.points[1], g.points[2]);
  const FccLayout &L = med.layout;
  const std::size_t np = L.padded_size();
  const StiffnessInversion inv(a);
  const double v_eff = inv.springs().volume_per_particle();
  std::string summary;
  auto pos = [&](int i, int j, int k) {
    return std::array<double, 3>{g.origin[0] + i * a, g.origin[1] + j * a, g.origin[2] + k * a};
  };

  if (scene.model && (scene.model->mode == "thomsen" || scene.model->mode == "cij")) {
    // Per-cell anisotropy: every model point certified first (cell_media.hpp),
    // then each site takes C_ij and rho interpolated between model points.
    const ModelSpec &ms = *scene.model;
    const CellModel cm = read_cell_model(ms, inv);
    med.rep = Representation::Full;
    med.full.assign(np, Coefficients{});
    med.mass.assign(np, 1.0);
    // Few distinct media (a blocky model): an indexed table instead.
    std::map<std::array<double, 22>, int> distinct;
    std::vector<int> site_entry(np, 0);
    std::vector<std::size_t> entry_site; // a site of each distinct medium
    bool few = scene.representation != "full";
    for_padded(L, [&](int i, int j, int k, std::size_t s) {
      const auto x = pos(i, j, k);
      Medium m;
      std::array<double, 22> key;
      int c = 0;
      for (int p = 0; p < 6; ++p)
        for (int q = p; q < 6; ++q) {
          key[c] = cm.grid.at(cij_names()[c], x);
          m.C(p, q) = m.C(q, p) = key[c];
          ++c;
        }
      m.rho = key[21] = cm.grid.at("rho", x);
      med.full[s] = inv.solve(m);
      med.mass[s] = m.rho * v_eff;
      if (few) {
        const auto [it, added] = distinct.emplace(key, int(distinct.size()));
        if (added)
          entry_site.push_back(s);
        site_entry[s] = it->second;
        few = distinct.size() <= 255;
      }
    });
    if (few) {
      med.rep = Representation::Indexed;
      for (const std::size_t s : entry_site) {
        med.table.push_back(med.full[s]);
        med.table_mass.push_back(med.mass[s]);
      }
      med.index.assign(np, 0);
      for_padded(L,
                 [&](int, int, int, std::size_t s) { med.index[s] = std::uint8_t(site_entry[s]); });
      med.full.clear();
      med.mass.clear();
    }
    out.dt_max = cm.dt_max;
    out.vp_max = cm.vp_max;
    out.distinct = cm.groups;
    out.summary = fmt::format(
        "{} model {}: {} model points, {} media up to scale certified in {:.3f} s (every site "
        "is a convex combination of them), fastest qP {:.0f} m/s; {} distinct site media",
        ms.mode == "thomsen" ? "TTI (Thomsen per cell)" : "C_ij per cell", model_description(ms),
        cm.cells, cm.groups, cm.certify_seconds, cm.vp_max,
        few ? std::to_string(distinct.size()) : "more than 255");
    return out;
  }

  if (scene.model) {
    const ModelSpec &ms = *scene.model;
    const std::array<double, 3> ext{g.extent(0), g.extent(1), g.extent(2)};
    GridModel gm;
    if (ms.generate.empty())
      gm = read_scene_model(ms, ms.mode == "scale" ? std::vector<std::string>{"vp", "rho"}
                                                   : std::vector<std::string>{"vp", "vs", "rho"});
    // vp, vs, rho at a site, from the file or the generated model.
    auto sample = [&](int i, int j, int k) {
      const auto x = pos(i, j, k);
      if (!ms.generate.empty()) {
        const double vp = thrust_fold_vp(i * a, j * a, k * a, ext, ms.vp_range);
        return std::array<double, 3>{vp, vp / std::sqrt(3.0), gardner_rho(vp)};
      }
      return std::array<double, 3>{gm.at("vp", x), ms.mode == "scale" ? 0.0 : gm.at("vs", x),
                                   gm.at("rho", x)};
    };
    double vmax = 0, vmin = INFINITY;
    if (ms.mode == "scale") {
      // The paper's C(x) = vp(x)^2 rho(x) C_base / C33_base: one scalar per particle.
      validate(ms.base, "model.base");
      const Coefficients base = inv.solve(ms.base);
      const Certificate cert = certify(ms.base, inv, base);
      require_stable(cert, "model.base");
      med.rep = Representation::Scaled;
      med.table = {base};
      med.scale.assign(np, 1.0);
      med.mass.assign(np, ms.base.rho * v_eff);
      for_padded(L, [&](int i, int j, int k, std::size_t s) {
        const auto v = sample(i, j, k);
        med.scale[s] = v[0] * v[0] * v[2] / ms.base.C(2, 2);
        med.mass[s] = v[2] * v_eff;
        vmax = std::max(vmax, v[0]);
        vmin = std::min(vmin, v[0]);
      });
      // Scaling C by s and m by rho/rho_base scales omega^2 by (vp / vp_base)^2:
      // the fastest site bounds the step.
      const double vp_base = std::sqrt(ms.base.C(2, 2) / ms.base.rho);
      out.dt_max = cert.dt_max * vp_base / vmax;
      out.vp_max = cert.vp_max * vmax / vp_base;
      out.distinct = 1;
      out.summary = fmt::format("scaled {} by {}, vp {:.0f}..{:.0f} m/s: {}", ms.base.label,
                                ms.generate.empty() ? "model " + model_description(ms)
                                                    : "a thrust-fold model",
                                vmin, vmax, cert.verdict);
      return out;
    }
    // Isotropic per site: 21 coefficients per particle (the inversion is
    // linear, so each site costs one back-substitution). Isotropic media are
    // lattice-stable for every Poisson ratio, with vp dt_max / a = 1.069.
    med.rep = Representation::Full;
    med.full.assign(np, Coefficients{});
    med.mass.assign(np, 1.0);
    double courant = 0;
    for_padded(L, [&](int i, int j, int k, std::size_t s) {
      const auto v = sample(i, j, k);
      const auto x = pos(i, j, k);
      Medium m;
      try {
        m = isotropic(v[0], v[1], v[2]);
      } catch (const InputError &e) {
        throw InputError(
            fmt::format("model.file: at x = ({}, {}, {}) m: {}", x[0], x[1], x[2], e.what()));
      }
      med.full[s] = inv.solve(m);
      med.mass[s] = v[2] * v_eff;
      vmax = std::max(vmax, v[0]);
      vmin = std::min(vmin, v[0]);
      if (courant == 0)
        courant = certify(m, inv, med.full[s]).courant;
    });
    out.dt_max = courant * a / vmax;
    out.vp_max = vmax;
    out.distinct = 1;
    out.summary = fmt::format("isotropic model {}, vp {:.0f}..{:.0f} m/s, Courant limit {:.4f}",
                              model_description(ms), vmin, vmax, courant);
    return out;
  }

  // Regions: the last region containing a site wins; distinct media are
  // inverted and certified once each.
  std::vector<int> region_of(np, 0);
  std::vector<int> used(scene.regions.size(), 0);
  for_padded(L, [&](int i, int j, int k, std::size_t s) {
    int r = 0;
    for (std::size_t q = 0; q < scene.regions.size(); ++q)
      if (region_contains(scene.regions[q], pos(i, j, k)))
        r = int(q);
    region_of[s] = r;
    used[r] = 1;
  });
  std::vector<int> table_of(scene.regions.size(), -1);
  out.dt_max = INFINITY;
  for (std::size_t q = 0; q < scene.regions.size(); ++q) {
    if (!used[q])
      continue;
    const Medium &m = scene.regions[q].medium;
    const std::string field = "medium[" + std::to_string(q) + "]";
    validate(m, field);
    const Coefficients c = inv.solve(m);
    const Certificate cert = certify(m, inv, c);
    require_stable(cert, field);
    table_of[q] = int(med.table.size());
    med.table.push_back(c);
    med.table_mass.push_back(m.rho * v_eff);
    out.dt_max = std::min(out.dt_max, cert.dt_max);
    out.vp_max = std::max(out.vp_max, cert.vp_max);
    summary += fmt::format(
        "  {}: {}\n", scene.regions[q].name.empty() ? field : scene.regions[q].name, cert.verdict);
  }
  if (med.table.size() > 255)
    throw InputError("medium: " + std::to_string(med.table.size()) +
                     " distinct media; allowed: at most 255");
  out.distinct = int(med.table.size());
  out.summary = summary;
  if (med.table.size() == 1 && scene.representation != "full") {
    med.rep = Representation::Uniform;
  } else {
    med.rep = Representation::Indexed;
    med.index.assign(np, 0);
    for_padded(L, [&](int, int, int, std::size_t s) {
      med.index[s] = std::uint8_t(table_of[region_of[s]]);
    });
  }
  if (scene.representation == "full") {
    SiteMedium f = med;
    f.rep = Representation::Full;
    f.full.assign(np, med.table[0]);
    f.mass.assign(np, med.table_mass[0]);
    for_padded(L, [&](int, int, int, std::size_t s) {
      f.full[s] = med.coefficients_at(s);
      f.mass[s] = med.mass_at(s);
    });
    f.index.clear();
    out.sites = f;
  }
  return out;
}

} // namespace dlm
