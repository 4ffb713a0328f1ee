#include "dlm/medium/scene_medium.hpp"

#include "dlm/io/model_file.hpp"
#include "dlm/lattice/certificate.hpp"
#include "dlm/medium/cell_media.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/scene/thrust_fold.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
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

// The slots a build fills, each with the cubic index point of the whole grid
// whose medium it takes: every site of the whole grid, or every slot of one
// box and its halo, a halo slot by the whole grid's own rule (halo_source: a
// neighbour's site, a periodic image, the nearest site behind a wall).
struct SiteWalk {
  FccLayout grid, local;
  const Subdomain *sub = nullptr;
  std::array<bool, 3> periodic{false, false, false};
  template <class F> void operator()(F &&f) const {
    if (!sub) {
      for (int i = 0; i < grid.nx; ++i)
        for (int j = 0; j < grid.ny; ++j)
          for (int m = 1; m <= grid.nz / 2; ++m)
            f(i, j, FccLayout::k_of(i, j, m), std::size_t(grid.index(i, j, m)));
      return;
    }
    for (int i = -2; i < local.nx + 2; ++i)
      for (int j = -2; j < local.ny + 2; ++j)
        for (int m = 0; m < local.nzh; ++m) {
          const std::size_t src =
              halo_source(grid, periodic, sub->box.origin[0] + i, sub->box.origin[1] + j, m);
          int gi = 0, gj = 0, gm = 0;
          grid.site_of(src, gi, gj, gm);
          f(gi, gj, FccLayout::k_of(gi, gj, gm), std::size_t(local.index(i, j, m)));
        }
  }
};

// The smallest lo and the largest hi over the ranks of a decomposed build.
void agree_range(const Subdomain *sub, const RankGroup &ranks, double &lo, double &hi) {
  if (!sub)
    return;
  for (const auto &p : share_doubles({lo, hi}, ranks)) {
    lo = std::min(lo, p[0]);
    hi = std::max(hi, p[1]);
  }
}

// Runs fill(); in a decomposed build the first input error any rank met is
// thrown on every rank (a lone rank's throw would leave the rest waiting).
template <class F> void fill_collectively(const Subdomain *sub, const RankGroup &ranks, F &&fill) {
  std::string error;
  try {
    fill();
  } catch (const InputError &e) {
    if (!sub)
      throw;
    error = e.what();
  }
  if (sub)
    error = first_message(error, ranks);
  if (!error.empty())
    throw InputError(error);
}

} // namespace

namespace {

// What every kind of build reads: the grid, the slots it fills (SiteWalk),
// the inversion and the ranks of a decomposed build.
struct MediumBuild {
  const Scene &scene;
  const GridSpec &g;
  double a;
  const Subdomain *sub;
  const RankGroup &ranks;
  std::size_t np;
  SiteWalk for_padded;
  const StiffnessInversion &inv;
  double v_eff;

  std::array<double, 3> pos(int i, int j, int k) const {
    return std::array<double, 3>{g.origin[0] + i * a, g.origin[1] + j * a, g.origin[2] + k * a};
  }
  void cell_model(SceneMedium &out) const;
  void grid_model(SceneMedium &out) const;
  template <class Sample>
  void scaled_model(const ModelSpec &ms, const Sample &sample, SceneMedium &out) const;
  template <class Sample>
  void isotropic_model(const ModelSpec &ms, const Sample &sample, SceneMedium &out) const;
  void regions(SceneMedium &out) const;
};

void MediumBuild::cell_model(SceneMedium &out) const {
  SiteMedium &med = out.sites;
  // Per-cell anisotropy: every model point certified first (cell_media.hpp),
  // then each site takes C_ij and rho interpolated between model points.
  const ModelSpec &ms = *scene.model;
  const CellModel cm = read_cell_model(ms, inv);
  med.rep = Representation::Full;
  med.full.assign(np, Coefficients{});
  med.mass.assign(np, 1.0);
  // Few distinct media (a blocky model): an indexed table instead. The
  // ranks of a decomposed build pool their media, so all decide alike.
  std::map<std::array<double, 22>, int> distinct;
  std::vector<std::array<double, 22>> key_of; // distinct's keys by number
  std::vector<int> site_entry(np, 0);
  bool few = scene.representation != "full";
  fill_collectively(sub, ranks, [&] {
    for_padded([&](int i, int j, int k, std::size_t s) {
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
          key_of.push_back(key);
        site_entry[s] = it->second;
        few = distinct.size() <= 255;
      }
    });
  });
  std::map<std::array<double, 22>, int> pooled = distinct;
  if (sub) {
    // A rank with too many sends one byte; the others their media's keys.
    const auto *b = reinterpret_cast<const unsigned char *>(key_of.data());
    const std::vector<unsigned char> mine =
        few ? std::vector<unsigned char>(b, b + key_of.size() * sizeof(key_of[0]))
            : std::vector<unsigned char>(1, 0);
    for (const auto &part : ranks.share(mine)) {
      few = few && part.size() != 1;
      for (std::size_t o = 0; few && o < part.size(); o += sizeof(key_of[0])) {
        std::array<double, 22> key;
        std::memcpy(key.data(), part.data() + o, sizeof key);
        pooled.emplace(key, 0);
      }
    }
    few = few && pooled.size() <= 255;
  }
  if (few) {
    // The table in the keys' order: the same on every rank.
    med.rep = Representation::Indexed;
    for (auto &[key, entry] : pooled) {
      entry = int(med.table.size());
      Medium m;
      int c = 0;
      for (int p = 0; p < 6; ++p)
        for (int q = p; q < 6; ++q, ++c)
          m.C(p, q) = m.C(q, p) = key[c];
      m.rho = key[21];
      med.table.push_back(inv.solve(m));
      med.table_mass.push_back(m.rho * v_eff);
    }
    med.index.assign(np, 0);
    for_padded([&](int, int, int, std::size_t s) {
      med.index[s] = std::uint8_t(pooled.at(key_of[site_entry[s]]));
    });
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
      few ? std::to_string(pooled.size()) : "more than 255");
}

// A model on a grid (read or generated), one scalar medium per site.
void MediumBuild::grid_model(SceneMedium &out) const {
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
  if (ms.mode == "scale")
    scaled_model(ms, sample, out);
  else
    isotropic_model(ms, sample, out);
}

template <class Sample>
void MediumBuild::scaled_model(const ModelSpec &ms, const Sample &sample, SceneMedium &out) const {
  SiteMedium &med = out.sites;
  double vmax = 0, vmin = INFINITY;
  // The paper's C(x) = vp(x)^2 rho(x) C_base / C33_base: one scalar per particle.
  validate(ms.base, "model.base");
  const Coefficients base = inv.solve(ms.base);
  const Certificate cert = certify(ms.base, inv, base);
  require_stable(cert, "model.base");
  med.rep = Representation::Scaled;
  med.table = {base};
  med.scale.assign(np, 1.0);
  med.mass.assign(np, ms.base.rho * v_eff);
  fill_collectively(sub, ranks, [&] {
    for_padded([&](int i, int j, int k, std::size_t s) {
      const auto v = sample(i, j, k);
      med.scale[s] = v[0] * v[0] * v[2] / ms.base.C(2, 2);
      med.mass[s] = v[2] * v_eff;
      vmax = std::max(vmax, v[0]);
      vmin = std::min(vmin, v[0]);
    });
  });
  agree_range(sub, ranks, vmin, vmax);
  // Scaling C by s and m by rho/rho_base scales omega^2 by (vp / vp_base)^2:
  // the fastest site bounds the step.
  const double vp_base = std::sqrt(ms.base.C(2, 2) / ms.base.rho);
  out.dt_max = cert.dt_max * vp_base / vmax;
  out.vp_max = cert.vp_max * vmax / vp_base;
  out.distinct = 1;
  out.summary =
      fmt::format("scaled {} by {}, vp {:.0f}..{:.0f} m/s: {}", ms.base.label,
                  ms.generate.empty() ? "model " + model_description(ms) : "a thrust-fold model",
                  vmin, vmax, cert.verdict);
}

template <class Sample>
void MediumBuild::isotropic_model(const ModelSpec &ms, const Sample &sample,
                                  SceneMedium &out) const {
  SiteMedium &med = out.sites;
  double vmax = 0, vmin = INFINITY;
  // Isotropic per site: 21 coefficients per particle (the inversion is
  // linear, so each site costs one back-substitution). Isotropic media are
  // lattice-stable for every Poisson ratio, with vp dt_max / a = 1.069.
  med.rep = Representation::Full;
  med.full.assign(np, Coefficients{});
  med.mass.assign(np, 1.0);
  auto medium_at = [&](const std::array<double, 3> &v, int i, int j, int k) {
    try {
      return isotropic(v[0], v[1], v[2]);
    } catch (const InputError &e) {
      const auto x = pos(i, j, k);
      throw InputError(
          fmt::format("model.file: at x = ({}, {}, {}) m: {}", x[0], x[1], x[2], e.what()));
    }
  };
  // The Courant number of the grid's first site, on every rank.
  const Medium first = medium_at(sample(0, 0, 0), 0, 0, 0);
  const double courant = certify(first, inv, inv.solve(first)).courant;
  fill_collectively(sub, ranks, [&] {
    for_padded([&](int i, int j, int k, std::size_t s) {
      const auto v = sample(i, j, k);
      med.full[s] = inv.solve(medium_at(v, i, j, k));
      med.mass[s] = v[2] * v_eff;
      vmax = std::max(vmax, v[0]);
      vmin = std::min(vmin, v[0]);
    });
  });
  agree_range(sub, ranks, vmin, vmax);
  out.dt_max = courant * a / vmax;
  out.vp_max = vmax;
  out.distinct = 1;
  out.summary = fmt::format("isotropic model {}, vp {:.0f}..{:.0f} m/s, Courant limit {:.4f}",
                            model_description(ms), vmin, vmax, courant);
}

void MediumBuild::regions(SceneMedium &out) const {
  SiteMedium &med = out.sites;
  std::string summary;
  // Regions: the last region containing a site wins; distinct media are
  // inverted and certified once each.
  std::vector<int> region_of(np, 0);
  std::vector<int> used(scene.regions.size(), 0);
  for_padded([&](int i, int j, int k, std::size_t s) {
    int r = 0;
    for (std::size_t q = 0; q < scene.regions.size(); ++q)
      if (region_contains(scene.regions[q], pos(i, j, k)))
        r = int(q);
    region_of[s] = r;
    used[r] = 1;
  });
  if (sub) {
    // Every rank tables the media used anywhere, so all tables agree.
    for (const auto &p : share_doubles(std::vector<double>(used.begin(), used.end()), ranks))
      for (std::size_t q = 0; q < used.size(); ++q)
        used[q] |= p[q] != 0 ? 1 : 0;
  }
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
    for_padded(
        [&](int, int, int, std::size_t s) { med.index[s] = std::uint8_t(table_of[region_of[s]]); });
  }
  if (scene.representation == "full") {
    SiteMedium f = med;
    f.rep = Representation::Full;
    f.full.assign(np, med.table[0]);
    f.mass.assign(np, med.table_mass[0]);
    for_padded([&](int, int, int, std::size_t s) {
      f.full[s] = med.coefficients_at(s);
      f.mass[s] = med.mass_at(s);
    });
    f.index.clear();
    out.sites = f;
  }
}

} // namespace

SceneMedium build_scene_medium(const Scene &scene, const std::optional<Subdomain> &subdomain,
                               const RankGroup &ranks) {
  const GridSpec &g = scene.grid;
  const double a = g.spacing;
  SceneMedium out;
  out.grid = FccLayout(g.points[0], g.points[1], g.points[2]);
  out.subdomain = subdomain;
  const Subdomain *sub = subdomain ? &*subdomain : nullptr;
  SiteMedium &med = out.sites;
  med.spacing = a;
  med.layout =
      sub ? FccLayout(sub->box.points[0], sub->box.points[1], sub->box.points[2]) : out.grid;
  const FccLayout &L = med.layout;
  const std::size_t np = L.padded_size();
  const StiffnessInversion inv(a);
  const MediumBuild build{scene,
                          g,
                          a,
                          sub,
                          ranks,
                          np,
                          SiteWalk{out.grid, L, sub, g.periodic},
                          inv,
                          inv.springs().volume_per_particle()};
  if (scene.model && (scene.model->mode == "thomsen" || scene.model->mode == "cij"))
    build.cell_model(out);
  else if (scene.model)
    build.grid_model(out);
  else
    build.regions(out);
  return out;
}

} // namespace dlm
