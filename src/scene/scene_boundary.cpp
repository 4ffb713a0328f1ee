// [boundary]: the free surface and the absorbing layers, and the layers
// dlm sizes when the scene does not (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <algorithm>
#include <cmath>

namespace dlm {

bool octahedral_pml_fits(const Scene &s) {
  return !s.model && s.regions.size() == 1 && !s.free_surface &&
         is_isotropic(s.regions[0].medium.C, 1e-9);
}

double pml_shift_frequency(const Scene &s, double vp_max) {
  const double a = s.grid.spacing;
  double f0 = INFINITY;
  for (const auto &src : s.sources)
    f0 = std::min(f0, src.wavelet == SourceSpec::Wavelet::Ricker ? src.f0 : vp_max / (10 * a));
  return std::isfinite(f0) ? f0 : vp_max / (10 * a);
}

namespace scene_file {

void read_boundary(const Tab &root, Scene &s) {
  static const Strings faces{"x-", "x+", "y-", "y+", "z-", "z+"};
  AbsorbingSpec &a = s.absorbing;
  for (int f = 0; f < 6; ++f)
    a.faces[f] = !s.grid.periodic[f / 2];
  const auto *bt = root.table("boundary");
  // dlm sizes the layers unless the scene chose them (a strength is the sponge's)
  a.sized =
      !bt || (!bt->contains("absorber") && !bt->contains("thickness") && !bt->contains("strength"));
  if (bt) {
    const Tab t(*bt, "boundary");
    t.allow({"free_surface", "absorber", "absorbing", "thickness", "strength", "reflection"});
    const std::string kind = t.choice("absorber", {"sponge", "pml"}, "sponge");
    a.absorber = kind == "pml" ? Absorber::Pml : Absorber::Sponge;
    if (a.absorber == Absorber::Pml)
      a.thickness = kDefaultPmlThickness;
    s.free_surface = t.boolean("free_surface").value_or(false);
    if (s.free_surface && s.grid.periodic[2])
      throw InputError("boundary.free_surface: true with grid.periodic z = true; allowed: a "
                       "free surface only on a non-periodic z axis");
    if (auto list = t.subset("absorbing", faces)) {
      a.faces.fill(false);
      for (const auto &name : *list) {
        const int f = static_cast<int>(std::find(faces.begin(), faces.end(), name) - faces.begin());
        if (s.grid.periodic[f / 2])
          throw InputError("boundary.absorbing: \"" + name + "\" is on a periodic axis " +
                           "(grid.periodic); allowed: faces of non-periodic axes");
        if (f == 4 && s.free_surface)
          throw InputError("boundary.absorbing: \"z-\" with boundary.free_surface = true; "
                           "allowed: the top face is either free or absorbing, not both");
        a.faces[f] = true;
      }
    } else if (s.free_surface) {
      a.faces[4] = false;
    }
    if (auto th = t.integer("thickness")) {
      if (*th < 0 || *th > 100000)
        throw InputError("boundary.thickness: " + std::to_string(*th) +
                         " sites; allowed: an integer >= 0");
      a.thickness = static_cast<int>(*th);
    }
    if (auto st = t.number("strength")) {
      if (!(*st >= 0) || !std::isfinite(*st))
        throw InputError("boundary.strength: " + num(*st) +
                         "; allowed: finite and >= 0 (0: the engine's default)");
      a.strength = *st;
    }
    if (auto r = t.number("reflection")) {
      if (a.absorber != Absorber::Pml)
        throw InputError("boundary.reflection: with boundary.absorber = \"sponge\"; allowed: "
                         "only with \"pml\" (the sponge's is boundary.strength)");
      if (!(*r > 0 && *r <= 0.1))
        throw InputError("boundary.reflection: " + num(*r) +
                         "; allowed: 0 < reflection <= 0.1 (the PML profile's theoretical "
                         "reflection; default " +
                         num(kDefaultPmlReflection) + ")");
      a.reflection = *r;
    }
  }
}

// The layers fit in the grid: per axis, (absorbing faces) x thickness < points.
void check_layers_fit(const Scene &s) {
  const AbsorbingSpec &a = s.absorbing;
  for (int i = 0; i < 3; ++i) {
    const int n = a.faces[2 * i] + a.faces[2 * i + 1];
    if (n == 0 || a.thickness == 0)
      continue;
    if (static_cast<long long>(n) * a.thickness >= s.grid.points[i]) {
      const int max = (s.grid.points[i] - 1) / n;
      throw InputError("boundary.thickness: " + std::to_string(a.thickness) +
                       " sites; allowed: at most " + std::to_string(max) + " for the " +
                       std::to_string(s.grid.points[i]) + " points along " +
                       std::string(1, "xyz"[i]) + " with " +
                       (n == 2 ? "absorbing layers on both faces" : "an absorbing layer"));
    }
  }
}

// A scene that chose neither boundary.absorber nor boundary.thickness: over
// one uniform isotropic medium without a free surface, the octahedral PML
// (engine/octahedral_pml.hpp), sized in wavelengths: a quarter of the S
// wavelength at the lowest source f0 where accuracy.target >= 0.02, half of
// it below, at least kDefaultPmlThickness sites and at most the sponge's
// default (so every scene that fitted the old default still fits).
// Measured on the side-by-side problem (perf/RESULTS.md, "The octahedral
// PML"): the echo, sqrt(misfit^2 - echo-free misfit^2), stays under a
// quarter of the target there (under 0.009 at 12 sites, h = 2 and 2.5 m,
// against 0.0125; 0.004 at half a wavelength, h = 2 m). Elsewhere the
// default sponge, as before.
void size_default_layers(const toml::table &doc, Scene &s) {
  AbsorbingSpec &a = s.absorbing;
  if (!a.sized)
    return;
  a.sized = false;
  if (!octahedral_pml_fits(s))
    return;
  double f0 = INFINITY;
  if (const auto *src = doc["source"].as_array())
    for (const auto &e : *src)
      if (const auto *t = e.as_table()) {
        const auto w = (*t)["wavelet"].value<std::string>();
        if (!w || *w == "ricker")
          f0 = std::min(f0, (*t)["f0"].value<double>().value_or(SourceSpec{}.f0));
      }
  const Medium &m = s.regions[0].medium;
  const double vs = std::sqrt(m.C(3, 3) / m.rho);
  int T = kDefaultPmlThickness;
  if (std::isfinite(f0) && f0 > 0)
    T = std::max(
        T, int(std::ceil((s.accuracy.target >= 0.02 ? 0.25 : 0.5) * vs / f0 / s.grid.spacing)));
  a.absorber = Absorber::Pml;
  a.thickness = std::min(T, kDefaultAbsorbingThickness);
  a.sized = true;
}

} // namespace scene_file
} // namespace dlm
