// [[medium]] (regions of one medium each) and [model] (a gridded model from
// HDF5 or SEG-Y files, or generated) (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace dlm::scene_file {

namespace fs = std::filesystem;

namespace {

const Strings kIsoKeys{"vp", "vs", "rho"};
const Strings kVtiKeys{"vp0", "vs0", "rho", "epsilon", "delta", "gamma", "tilt", "azimuth"};
const Strings kIgelKeys{"vp", "rho", "order"};
const Strings kVoigtKeys{"C", "file", "unit", "order", "rho"};
const Strings kMediumTypes{"isotropic", "vti", "igel1995", "voigt"};

const Strings &type_keys(const std::string &type) {
  if (type == "isotropic")
    return kIsoKeys;
  if (type == "vti")
    return kVtiKeys;
  if (type == "igel1995")
    return kIgelKeys;
  return kVoigtKeys;
}

std::string medium_type(const Tab &t) {
  if (!t.has("type"))
    t.missing("type", "one of " + quoted(kMediumTypes));
  return t.choice("type", kMediumTypes, "");
}

// Builds the medium from a table whose keys were already checked; the
// constructors' messages are prefixed with the table's path.
Medium read_medium(const Tab &t, const std::string &type, const fs::path &base_dir) {
  auto order = [&]() {
    const std::string s = t.choice("order", {"voigt", "paper"}, "voigt");
    return parse_voigt_order(s);
  };
  Medium m;
  try {
    if (type == "isotropic") {
      m = isotropic(t.number("vp", "vp in m/s"), t.number("vs", "vs in m/s"),
                    t.number("rho", "rho in kg/m^3"));
    } else if (type == "vti") {
      m = vti_thomsen(t.number("vp0", "vp0 in m/s"), t.number("vs0", "vs0 in m/s"),
                      t.number("rho", "rho in kg/m^3"),
                      t.number("epsilon", "Thomsen epsilon (dimensionless)"),
                      t.number("delta", "Thomsen delta (dimensionless)"),
                      t.number("gamma", "Thomsen gamma (dimensionless)"),
                      t.number("tilt").value_or(0.0), t.number("azimuth").value_or(0.0));
    } else if (type == "igel1995") {
      m = igel1995(t.number("vp", "vp in m/s"), t.number("rho", "rho in kg/m^3"), order());
    } else {
      const std::string unit = t.choice("unit", {"Pa", "GPa"}, "Pa");
      const double scale = unit == "GPa" ? 1e9 : 1.0;
      const double rho = t.number("rho", "rho in kg/m^3");
      if (t.has("C") == t.has("file"))
        throw InputError(t.key("C") + ": give exactly one of " + t.key("C") + " (6x6 array) and " +
                         t.key("file") + " (6x6 text file)");
      if (t.has("file")) {
        const fs::path p = resolve(base_dir, *t.string("file"));
        try {
          m = from_voigt_file(p.string(), rho, order(), scale);
        } catch (const InputError &e) {
          throw InputError(t.key("file") + ": " + e.what());
        }
      } else {
        const auto *rows = t.array("C");
        const std::string want = "a 6x6 array of numbers (6 rows of 6)";
        if (rows->size() != 6)
          throw InputError(t.key("C") + ": " + std::to_string(rows->size()) +
                           " rows; allowed: " + want);
        Mat6 c;
        for (int i = 0; i < 6; ++i) {
          const auto *row = (*rows)[i].as_array();
          if (!row || row->size() != 6)
            throw InputError(t.key("C") + "[" + std::to_string(i) + "]: " + show((*rows)[i]) +
                             "; allowed: " + want);
          for (int j = 0; j < 6; ++j) {
            const auto v = (*row)[j].value<double>();
            if (!v || !(*row)[j].is_number())
              throw InputError(t.key("C") + "[" + std::to_string(i) + "][" + std::to_string(j) +
                               "]: " + show((*row)[j]) + "; allowed: " + want);
            c(i, j) = *v * scale;
          }
        }
        m.C = to_standard_voigt(c, order());
        m.rho = rho;
        m.label = "voigt";
      }
    }
  } catch (const InputError &e) {
    const std::string msg = e.what();
    // Our own messages already start with the path.
    if (msg.rfind(t.path(), 0) == 0)
      throw;
    throw InputError(t.path() + ": " + msg);
  }
  validate(m, t.path());
  return m;
}

} // namespace

// Coverage of the grid by the regions when no model fills it: sites no
// region claims would have no medium.
void check_coverage(const Scene &s, const Geometry &geo) {
  std::vector<std::array<Arr3, 2>> boxes;
  for (const auto &r : s.regions) {
    if (r.shape == RegionSpec::Shape::Everywhere)
      return;
    if (r.shape == RegionSpec::Shape::Box)
      boxes.push_back({r.min, r.max});
    else
      boxes.push_back({Arr3{-1e300, -1e300, r.z_top}, Arr3{1e300, 1e300, r.z_bottom}});
  }
  std::array<std::vector<double>, 3> cuts;
  for (int i = 0; i < 3; ++i) {
    cuts[i] = {geo.lo(i), geo.hi(i)};
    for (const auto &b : boxes)
      for (double c : {b[0][i], b[1][i]})
        if (c > geo.lo(i) && c < geo.hi(i))
          cuts[i].push_back(c);
    std::sort(cuts[i].begin(), cuts[i].end());
  }
  for (size_t a = 0; a + 1 < cuts[0].size(); ++a)
    for (size_t b = 0; b + 1 < cuts[1].size(); ++b)
      for (size_t c = 0; c + 1 < cuts[2].size(); ++c) {
        const Arr3 p{0.5 * (cuts[0][a] + cuts[0][a + 1]), 0.5 * (cuts[1][b] + cuts[1][b + 1]),
                     0.5 * (cuts[2][c] + cuts[2][c + 1])};
        bool covered = false;
        for (const auto &bx : boxes) {
          bool in = true;
          for (int i = 0; i < 3; ++i)
            in = in && p[i] >= bx[0][i] && p[i] <= bx[1][i];
          covered = covered || in;
        }
        if (!covered)
          throw InputError("medium: the regions leave part of the grid without "
                           "a medium, e.g. "
                           "around " +
                           vec(p) + " m; allowed: regions that cover the grid (" +
                           geo.grid_ranges() +
                           "), e.g. a first region = \"everywhere\", or "
                           "a [model]");
      }
}

void read_media(const Tab &root, Scene &s, const fs::path &base_dir) {
  static const Strings shapes{"everywhere", "box", "layer"};
  Strings every_key{"name", "region", "type", "min", "max", "z_top", "z_bottom"};
  for (const auto &t : root.tables("medium")) {
    RegionSpec r;
    const std::string shape = t.choice("region", shapes, "everywhere");
    Strings allowed{"name", "region", "type"};
    if (shape == "box")
      allowed.insert(allowed.end(), {"min", "max"});
    if (shape == "layer")
      allowed.insert(allowed.end(), {"z_top", "z_bottom"});
    if (!t.has("type")) {
      Strings all = every_key;
      for (const auto &ty : kMediumTypes)
        all.insert(all.end(), type_keys(ty).begin(), type_keys(ty).end());
      t.allow(all); // so that a misspelt `type` is named as such, not as missing
    }
    const std::string type = medium_type(t);
    allowed.insert(allowed.end(), type_keys(type).begin(), type_keys(type).end());
    Strings other = every_key;
    for (const auto &ty : kMediumTypes)
      other.insert(other.end(), type_keys(ty).begin(), type_keys(ty).end());
    t.allow(allowed, "type = \"" + type + "\", region = \"" + shape + "\"", other);
    r.name = t.string("name").value_or(t.path());
    if (shape == "box") {
      r.shape = RegionSpec::Shape::Box;
      r.min = t.vec3("min", "the box's lower corner [x, y, z] in m");
      r.max = t.vec3("max", "the box's upper corner [x, y, z] in m");
      for (int i = 0; i < 3; ++i)
        if (!(r.min[i] < r.max[i]))
          throw InputError(t.key("min") + ": " + vec(r.min) + " with " + t.key("max") + " = " +
                           vec(r.max) + "; allowed: min < max on every axis");
    } else if (shape == "layer") {
      r.shape = RegionSpec::Shape::Layer;
      r.z_top = t.number("z_top", "the layer's top depth in m");
      r.z_bottom = t.number("z_bottom", "the layer's bottom depth in m");
      if (!(r.z_top < r.z_bottom) || !std::isfinite(r.z_top) || !std::isfinite(r.z_bottom))
        throw InputError(t.key("z_bottom") + ": " + num(r.z_bottom) + " m with " + t.key("z_top") +
                         " = " + num(r.z_top) +
                         " m; allowed: finite, z_top < z_bottom (z is depth, down)");
    }
    r.medium = read_medium(t, type, base_dir);
    s.regions.push_back(std::move(r));
  }
}

namespace {

// The quantities of each mode (HDF5 datasets, or SEG-Y keys naming files);
// thomsen's tilt and azimuth are optional (0 where absent).
const Strings kModelModes{"scale", "isotropic", "thomsen", "cij"};

Strings model_quantities(const std::string &md) {
  Strings cij;
  for (int i = 1; i <= 6; ++i)
    for (int j = i; j <= 6; ++j)
      cij.push_back("c" + std::to_string(i) + std::to_string(j));
  if (md == "scale")
    return {"vp", "rho"};
  if (md == "isotropic")
    return {"vp", "vs", "rho"};
  if (md == "thomsen")
    return {"vp0", "vs0", "rho", "epsilon", "delta", "gamma", "tilt", "azimuth"};
  Strings q = cij;
  q.push_back("rho");
  return q;
}

// format = "segy": one SEG-Y file per quantity, and how its axes map to x, y, z.
void read_segy_model(const Tab &t, const std::string &mode, ModelSpec &m,
                     const fs::path &base_dir) {
  Strings allowed{"format", "mode", "base", "axes", "spacing", "origin"},
      other{"file", "generate", "vp_range"};
  for (const auto &q : model_quantities(mode))
    allowed.push_back(q);
  for (const auto &md : kModelModes)
    for (const auto &q : model_quantities(md))
      if (std::find(allowed.begin(), allowed.end(), q) == allowed.end() &&
          std::find(other.begin(), other.end(), q) == other.end())
        other.push_back(q);
  t.allow(allowed, "format = \"segy\", mode = \"" + mode + "\"", other);
  m.mode = mode;
  // One SEG-Y file per quantity; the reader checks their contents.
  for (const auto &q : model_quantities(mode)) {
    const bool needed = q != "tilt" && q != "azimuth";
    const auto f = t.string(q);
    if (!f) {
      if (needed)
        t.missing(q, "a SEG-Y file of " + q + " for format = \"segy\", mode = \"" + mode + "\"");
      continue;
    }
    const fs::path p = resolve(base_dir, *f);
    std::ifstream in(p, std::ios::binary);
    if (!in || fs::is_directory(p))
      throw InputError(t.key(q) + ": \"" + *f + "\" (" + p.string() +
                       ") does not exist or is not readable; allowed: a readable SEG-Y file");
    m.files[q] = p.string();
  }
  if (auto ax = t.strings("axes")) {
    Strings sorted = *ax, want{"crossline", "inline", "sample"};
    std::sort(sorted.begin(), sorted.end());
    if (sorted != want)
      throw InputError(t.key("axes") + ": " + show(*t.get("axes")) +
                       "; allowed: a permutation of [\"inline\", \"crossline\", \"sample\"] "
                       "(the SEG-Y axes that become x, y, z)");
    m.axes = {(*ax)[0], (*ax)[1], (*ax)[2]};
  }
  if (auto sp = t.vec3("spacing")) {
    for (int c = 0; c < 3; ++c)
      if (!((*sp)[c] >= 0))
        throw InputError(t.key("spacing") + ": " + vec(sp->data(), 3) +
                         " m; allowed: >= 0 per axis x, y, z (0: from the SEG-Y headers)");
    m.spacing = *sp;
  }
  if (auto o = t.vec3("origin"))
    m.origin = *o;
}

// format = "hdf5": one file, or a generated model.
void read_hdf5_model(const Tab &t, const std::string &mode, ModelSpec &m,
                     const fs::path &base_dir) {
  Strings other{"axes", "spacing", "origin"};
  for (const auto &md : kModelModes)
    for (const auto &q : model_quantities(md))
      if (std::find(other.begin(), other.end(), q) == other.end())
        other.push_back(q);
  t.allow({"format", "file", "generate", "mode", "base", "vp_range"}, "format = \"hdf5\"", other);
  if (t.has("file") == t.has("generate"))
    throw InputError("model.file: give exactly one of model.file (HDF5) and model.generate");
  if (t.has("generate") && (mode == "thomsen" || mode == "cij"))
    throw InputError("model.generate: not used with model.mode = \"" + mode +
                     "\"; allowed: mode \"scale\" or \"isotropic\" (per-cell anisotropy "
                     "comes from model.file or SEG-Y files)");
  if (auto f = t.string("file")) {
    // The engine reads the HDF5 file; here only that it can be opened.
    const fs::path p = resolve(base_dir, *f);
    std::ifstream in(p, std::ios::binary);
    if (!in || fs::is_directory(p))
      throw InputError("model.file: \"" + *f + "\" (" + p.string() +
                       ") does not exist or is not readable; allowed: a readable HDF5 file");
    m.path = p.string();
    if (t.has("vp_range"))
      throw InputError("model.vp_range: " + show(*t.get("vp_range")) +
                       " is only used with model.generate");
  } else {
    m.generate = t.choice("generate", {"thrust_fold"}, "");
    if (auto r = t.numbers("vp_range", 2)) {
      if (!((*r)[0] > 0 && (*r)[0] < (*r)[1]))
        throw InputError("model.vp_range: " + vec(r->data(), 2) + " m/s; allowed: 0 < min < max");
      m.vp_range = {(*r)[0], (*r)[1]};
    }
  }
}

// mode = "scale": model.base, the medium the model's vp and rho scale.
Medium read_model_base(const Tab &t, const fs::path &base_dir) {
  const auto *bt = t.table("base");
  if (!bt)
    t.missing("base", "a medium table for mode = \"scale\", e.g. base = { type = "
                      "\"igel1995\", vp = 3000.0, rho = 2000.0, order = \"paper\" }");
  const Tab b(*bt, "model.base");
  Strings allowed{"name", "type"};
  if (!b.has("type")) {
    Strings all = allowed;
    for (const auto &ty : kMediumTypes)
      all.insert(all.end(), type_keys(ty).begin(), type_keys(ty).end());
    b.allow(all);
  }
  const std::string type = medium_type(b);
  allowed.insert(allowed.end(), type_keys(type).begin(), type_keys(type).end());
  Strings other;
  for (const auto &ty : kMediumTypes)
    other.insert(other.end(), type_keys(ty).begin(), type_keys(ty).end());
  b.allow(allowed, "type = \"" + type + "\"", other);
  return read_medium(b, type, base_dir);
}

} // namespace

void read_model(const Tab &root, Scene &s, const fs::path &base_dir) {
  const auto *mt = root.table("model");
  if (!mt)
    return;
  const Tab t(*mt, "model");
  ModelSpec m;
  m.format = t.choice("format", {"hdf5", "segy"}, "hdf5");
  const std::string mode = t.choice("mode", kModelModes, "scale");
  if (m.format == "segy")
    read_segy_model(t, mode, m, base_dir);
  else
    read_hdf5_model(t, mode, m, base_dir);
  m.mode = mode;
  if (m.mode == "scale") {
    m.base = read_model_base(t, base_dir);
  } else if (t.has("base")) {
    throw InputError("model.base: is only used with model.mode = \"scale\" (mode is \"" + m.mode +
                     "\")");
  }
  s.model = std::move(m);
}

} // namespace dlm::scene_file
