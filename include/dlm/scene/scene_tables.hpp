// The scene file's tables, one reader each (docs/scenes.md, "Scene file
// reference"), called in order by parse_table (src/scene/scene.cpp). Each
// checks its table's keys before reading a value, so a misspelt key is
// reported as such rather than as a missing required one. Only src/scene/
// includes it (toml_fields.hpp).
#pragma once

#include "dlm/scene/scene.hpp"
#include "dlm/scene/toml_fields.hpp"

#include <filesystem>
#include <string>

namespace dlm::scene_file {

// The top-level tables a scene may have.
extern const Strings kTopKeys;

// ---------------------------------------------------------------- geometry

struct Geometry {
  GridSpec grid;
  AbsorbingSpec abs;
  const char *axis = "xyz";
  double lo(int i) const { return grid.origin[i]; }
  double hi(int i) const { return grid.origin[i] + grid.extent(i); }
  double tol() const { return 1e-9 * grid.spacing; }
  double layer() const { return grid.spacing * abs.thickness; }

  std::string ranges(const Arr3 &lo3, const Arr3 &hi3) const {
    std::string s;
    for (int i = 0; i < 3; ++i)
      s += (i ? ", " : "") + std::string(1, axis[i]) + " in [" + num(lo3[i]) + ", " + num(hi3[i]) +
           "]";
    return s + " m";
  }
  std::string grid_ranges() const { return ranges({lo(0), lo(1), lo(2)}, {hi(0), hi(1), hi(2)}); }

  void inside(const std::string &key, const Arr3 &p) const {
    for (int i = 0; i < 3; ++i)
      if (p[i] < lo(i) - tol() || p[i] > hi(i) + tol())
        throw InputError(key + ": " + vec(p) + " m is outside the grid; allowed: " + grid_ranges());
  }

  // Sources and receivers must not sit in an absorbing layer: the motion there
  // is damped, so a source would be weakened and a receiver would record less.
  void outside_layers(const std::string &key, const Arr3 &p) const {
    inside(key, p);
    Arr3 l{lo(0), lo(1), lo(2)}, h{hi(0), hi(1), hi(2)};
    for (int f = 0; f < 6; ++f) {
      if (!abs.faces[f])
        continue;
      if (f % 2 == 0)
        l[f / 2] += layer();
      else
        h[f / 2] -= layer();
    }
    static const char *faces[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};
    for (int f = 0; f < 6; ++f) {
      const int i = f / 2;
      if (!abs.faces[f])
        continue;
      const bool in = f % 2 == 0 ? p[i] < l[i] - tol() : p[i] > h[i] + tol();
      if (in)
        throw InputError(key + ": " + vec(p) + " m is inside the absorbing layer on face " +
                         faces[f] + " (" + std::to_string(abs.thickness) + " sites x " +
                         num(grid.spacing) + " m = " + num(layer()) + " m); allowed: " +
                         ranges(l, h) + " (or change boundary.thickness / boundary.absorbing)");
    }
  }
};

// [grid], [time], [accuracy], [parallel] (scene_grid_time.cpp).
GridSpec read_grid(const Tab &root);
TimeSpec read_time(const Tab &root);
void read_accuracy(const Tab &root, Scene &s);
void read_parallel(const Tab &root, Scene &s);

// [boundary] and the absorbing layers' defaults (scene_boundary.cpp).
void read_boundary(const Tab &root, Scene &s);
void size_default_layers(const toml::table &doc, Scene &s);
void check_layers_fit(const Scene &s);

// [[medium]] and [model] (scene_media.cpp).
void read_media(const Tab &root, Scene &s, const std::filesystem::path &base_dir);
void read_model(const Tab &root, Scene &s, const std::filesystem::path &base_dir);
void check_coverage(const Scene &s, const Geometry &geo);

// [[source]], [[receiver]], [[receiver_line]], [[receiver_grid]] (scene_sources.cpp).
void read_sources(const Tab &root, Scene &s, const Geometry &geo,
                  const std::filesystem::path &base_dir);
void read_receivers(const Tab &root, Scene &s, const Geometry &geo);

// [snapshots] and [output] (scene_output.cpp).
void read_snapshots(const Tab &root, Scene &s, const Geometry &geo);
void read_output(const Tab &root, Scene &s, const std::string &origin);

// dlm run --set KEY=VALUE: applies one override to the parsed document in
// place; returns the key in message form (scene_overrides.cpp).
std::string apply_override(toml::table &root, const std::string &spec);

} // namespace dlm::scene_file
