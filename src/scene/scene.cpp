// Scene parsing and validation (schema: README.md, "Scene file reference").
//
// Every table's keys are checked against the keys allowed in its context
// before any value is read, so a misspelt key is reported as such (with the
// nearest valid key) rather than as a missing required one.
#include "dlm/scene/scene.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace dlm {
namespace {

namespace fs = std::filesystem;
using Strings = std::vector<std::string>;
using Arr3 = std::array<double, 3>;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string join(const Strings &v, const std::string &sep = ", ") {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i)
    out += (i ? sep : "") + v[i];
  return out;
}

std::string quoted(const Strings &v) {
  Strings q;
  for (const auto &s : v)
    q.push_back("\"" + s + "\"");
  return join(q);
}

std::string vec(const double *v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i)
    s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}
std::string vec(const Arr3 &v) { return vec(v.data(), 3); }

// The value as it would read in the scene file, shortened for messages.
std::string show(const toml::node &n) {
  if (auto s = n.as_string())
    return "\"" + s->get() + "\"";
  if (auto i = n.as_integer())
    return std::to_string(i->get());
  if (auto f = n.as_floating_point())
    return num(f->get());
  if (auto b = n.as_boolean())
    return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string s = "[";
    for (size_t i = 0; i < a->size(); ++i) {
      if (i == 8) {
        s += ", ...";
        break;
      }
      s += (i ? ", " : "") + show((*a)[i]);
    }
    return s + "]";
  }
  if (n.is_table())
    return "{...}";
  std::ostringstream s; // dates and times
  n.visit([&](const auto &v) {
    if constexpr (toml::is_date<decltype(v)> || toml::is_time<decltype(v)> ||
                  toml::is_date_time<decltype(v)>)
      s << v;
  });
  return s.str();
}

std::string type_name(const toml::node &n) {
  switch (n.type()) {
  case toml::node_type::string:
    return "a string";
  case toml::node_type::integer:
    return "an integer";
  case toml::node_type::floating_point:
    return "a floating-point number";
  case toml::node_type::boolean:
    return "a boolean";
  case toml::node_type::array:
    return "an array";
  case toml::node_type::table:
    return "a table";
  default:
    return "a date/time";
  }
}

[[noreturn]] void wrong_type(const std::string &key, const toml::node &n,
                             const std::string &allowed) {
  throw InputError(key + ": " + show(n) + " is " + type_name(n) + "; allowed: " + allowed);
}

size_t edit_distance(const std::string &a, const std::string &b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      const bool same = std::tolower(a[i - 1]) == std::tolower(b[j - 1]);
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string dotted(const std::string &prefix, const std::string &key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// "grid.spacng: unknown key; did you mean grid.spacing?" -- or the list of
// allowed keys when nothing is close.
[[noreturn]] void unknown_key(const std::string &prefix, const std::string &key,
                              const Strings &allowed, const std::string &context = "") {
  std::string best;
  size_t best_d = std::string::npos;
  for (const auto &k : allowed) {
    const size_t d = edit_distance(key, k);
    if (d < best_d)
      best_d = d, best = k;
  }
  std::string msg = dotted(prefix, key) + ": unknown key";
  // Close enough to be a typo: at most a third of the letters wrong.
  if (!best.empty() && best_d <= std::max<size_t>(2, key.size() / 3))
    msg += "; did you mean " + dotted(prefix, best) + "?";
  else
    msg += "; allowed keys: " + join(allowed);
  if (!context.empty())
    msg += " (with " + context + ")";
  throw InputError(msg);
}

// A table being read, with its dotted path for messages.
class Tab {
public:
  Tab(const toml::table &t, std::string path) : t_(t), path_(std::move(path)) {}
  const std::string &path() const { return path_; }
  std::string key(const std::string &k) const { return dotted(path_, k); }
  bool has(const std::string &k) const { return t_.contains(k); }
  const toml::node *get(const std::string &k) const { return t_.get(k); }

  // Rejects keys not in `allowed`; `context` says what selected that set
  // (e.g. type = "vti"), so that a key of another context (`other`) is
  // explained as unused here rather than as a typo.
  void allow(const Strings &allowed, const std::string &context = "",
             const Strings &other = {}) const {
    auto in = [](const Strings &v, const std::string &k) {
      return std::find(v.begin(), v.end(), k) != v.end();
    };
    for (auto &&[k, v] : t_) {
      (void)v;
      const std::string ks(k.str());
      if (in(allowed, ks))
        continue;
      if (in(other, ks))
        throw InputError(key(ks) + ": not used with " + context +
                         "; allowed keys: " + join(allowed));
      unknown_key(path_, ks, allowed, context);
    }
  }

  [[noreturn]] void missing(const std::string &k, const std::string &what) const {
    throw InputError(key(k) + ": missing; required: " + what);
  }

  std::optional<double> number(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return std::nullopt;
    if (auto i = n->as_integer())
      return static_cast<double>(i->get());
    if (auto f = n->as_floating_point())
      return f->get();
    wrong_type(key(k), *n, "a number");
  }
  double number(const std::string &k, const std::string &what) const {
    if (auto v = number(k))
      return *v;
    missing(k, what);
  }

  std::optional<long long> integer(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return std::nullopt;
    if (auto i = n->as_integer())
      return i->get();
    wrong_type(key(k), *n, "an integer");
  }

  std::optional<bool> boolean(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return std::nullopt;
    if (auto b = n->as_boolean())
      return b->get();
    wrong_type(key(k), *n, "true or false");
  }

  std::optional<std::string> string(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return std::nullopt;
    if (auto s = n->as_string())
      return s->get();
    wrong_type(key(k), *n, "a string");
  }

  // A string from a fixed set; the message lists the allowed values.
  std::string choice(const std::string &k, const Strings &allowed, const std::string &def) const {
    const auto s = string(k);
    if (!s)
      return def;
    if (std::find(allowed.begin(), allowed.end(), *s) == allowed.end())
      throw InputError(key(k) + ": \"" + *s + "\" is not allowed; allowed: " + quoted(allowed));
    return *s;
  }

  const toml::array *array(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return nullptr;
    if (auto a = n->as_array())
      return a;
    wrong_type(key(k), *n, "an array");
  }

  // A fixed-length array of finite numbers (n == 0: any length).
  std::optional<std::vector<double>> numbers(const std::string &k, size_t n) const {
    const auto *a = array(k);
    if (!a)
      return std::nullopt;
    const std::string want =
        n ? "an array of " + std::to_string(n) + " numbers" : "an array of numbers";
    if (n && a->size() != n)
      throw InputError(key(k) + ": " + show(*a) + " has " + std::to_string(a->size()) +
                       " elements; allowed: " + want);
    std::vector<double> out;
    for (const auto &e : *a) {
      if (auto i = e.as_integer())
        out.push_back(static_cast<double>(i->get()));
      else if (auto f = e.as_floating_point())
        out.push_back(f->get());
      else
        throw InputError(key(k) + ": " + show(*a) + " contains " + show(e) + " (" + type_name(e) +
                         "); allowed: " + want);
      if (!std::isfinite(out.back()))
        throw InputError(key(k) + ": " + show(*a) +
                         " contains a non-finite number; allowed: " + want + ", all finite");
    }
    return out;
  }
  std::optional<Arr3> vec3(const std::string &k) const {
    const auto v = numbers(k, 3);
    if (!v)
      return std::nullopt;
    return Arr3{(*v)[0], (*v)[1], (*v)[2]};
  }
  Arr3 vec3(const std::string &k, const std::string &what) const {
    if (auto v = vec3(k))
      return *v;
    missing(k, what);
  }

  std::optional<Strings> strings(const std::string &k) const {
    const auto *a = array(k);
    if (!a)
      return std::nullopt;
    Strings out;
    for (const auto &e : *a) {
      if (auto s = e.as_string())
        out.push_back(s->get());
      else
        throw InputError(key(k) + ": " + show(*a) + " contains " + show(e) + " (" + type_name(e) +
                         "); allowed: an array of strings");
    }
    return out;
  }
  // A subset of `allowed`, without repeats.
  std::optional<Strings> subset(const std::string &k, const Strings &allowed) const {
    auto v = strings(k);
    if (!v)
      return std::nullopt;
    std::set<std::string> seen;
    for (const auto &s : *v) {
      if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
        throw InputError(key(k) + ": \"" + s + "\" is not allowed; allowed: " + quoted(allowed));
      if (!seen.insert(s).second)
        throw InputError(key(k) + ": \"" + s + "\" is listed twice; allowed: each once");
    }
    return v;
  }

  const toml::table *table(const std::string &k) const {
    const auto *n = get(k);
    if (!n)
      return nullptr;
    if (auto t = n->as_table())
      return t;
    wrong_type(key(k), *n, "a table");
  }

  // [[name]]: an array of tables.
  std::vector<Tab> tables(const std::string &k) const {
    std::vector<Tab> out;
    const auto *n = get(k);
    if (!n)
      return out;
    if (n->is_table())
      throw InputError(key(k) + ": is a single table; allowed: an array of tables, written [[" + k +
                       "]]");
    const auto *a = n->as_array();
    if (!a)
      wrong_type(key(k), *n, "an array of tables, written [[" + k + "]]");
    for (size_t i = 0; i < a->size(); ++i) {
      const std::string p = key(k) + "[" + std::to_string(i) + "]";
      const auto *t = (*a)[i].as_table();
      if (!t)
        wrong_type(p, (*a)[i], "a table");
      out.emplace_back(*t, p);
    }
    return out;
  }

private:
  const toml::table &t_;
  std::string path_;
};

void require_positive(const std::string &key, double v, const std::string &unit) {
  if (!(v > 0) || !std::isfinite(v))
    throw InputError(key + ": " + num(v) + (unit.empty() ? "" : " " + unit) +
                     "; allowed: finite and > 0");
}

// ---------------------------------------------------------------- media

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

fs::path resolve(const fs::path &base_dir, const std::string &file) {
  const fs::path p(file);
  return p.is_absolute() || base_dir.empty() ? p : base_dir / p;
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

GridSpec read_grid(const Tab &root) {
  const auto *gt = root.table("grid");
  if (!gt)
    root.missing("grid", "a [grid] table with spacing and extent or points");
  const Tab t(*gt, "grid");
  t.allow({"spacing", "extent", "points", "origin", "periodic"});
  GridSpec g;
  if (const auto *n = t.get("spacing"); n && n->is_string()) {
    if (*t.string("spacing") != "auto")
      throw InputError("grid.spacing: \"" + *t.string("spacing") +
                       "\" is a string; allowed: a number (m) or \"auto\"");
    if (!t.has("extent"))
      throw InputError("grid.spacing: \"auto\" without grid.extent; allowed: \"auto\" with "
                       "grid.extent (grid.points would change the model's size with the spacing)");
    // Provisional and fine (thin absorbing layers): the planner replaces it.
    const Arr3 e = *t.vec3("extent");
    g.spacing_auto = true;
    g.spacing = std::max(1e-9, std::min({e[0], e[1], e[2]})) / 256.0;
  } else {
    g.spacing = t.number("spacing", "the lattice spacing a in m, finite and > 0, or \"auto\"");
  }
  require_positive(t.key("spacing"), g.spacing, "m");
  if (t.has("extent") && t.has("points"))
    throw InputError("grid.extent: given together with grid.points; allowed: exactly one");
  if (t.has("points")) {
    const auto *a = t.array("points");
    if (a->size() != 3)
      throw InputError("grid.points: " + show(*a) + "; allowed: an array of 3 integers");
    for (int i = 0; i < 3; ++i) {
      const auto v = (*a)[i].as_integer();
      if (!v)
        throw InputError("grid.points: " + show(*a) + " contains " + show((*a)[i]) +
                         "; allowed: an array of 3 integers");
      // The FCC sublattice (i+j+k even) tiles only with even counts.
      if (v->get() < 2 || v->get() % 2 != 0 || v->get() > 1000000)
        throw InputError("grid.points: " + show(*a) + "; allowed: even integers in [2, 1000000]");
      g.points[i] = static_cast<int>(v->get());
    }
  } else if (t.has("extent")) {
    const Arr3 e = *t.vec3("extent");
    for (int i = 0; i < 3; ++i) {
      if (!(e[i] > 0))
        throw InputError("grid.extent: " + vec(e) + " m; allowed: every component > 0");
      // Enough points to cover the extent, rounded up to an even count.
      const double cells = std::ceil(e[i] / g.spacing * (1 - 1e-12));
      if (cells > 1e6)
        throw InputError("grid.extent: " + vec(e) + " m with grid.spacing = " + num(g.spacing) +
                         " m needs " + num(cells + 1) +
                         " points on an axis; allowed: at most 1000000");
      int n = static_cast<int>(cells) + 1;
      g.points[i] = n + (n % 2);
    }
  } else {
    t.missing("extent", "grid.extent = [x, y, z] (m) or grid.points = [nx, ny, nz]");
  }
  g.origin = t.vec3("origin").value_or(g.origin);
  if (const auto *a = t.array("periodic")) {
    if (a->size() != 3)
      throw InputError("grid.periodic: " + show(*a) + "; allowed: an array of 3 booleans");
    for (int i = 0; i < 3; ++i) {
      const auto b = (*a)[i].as_boolean();
      if (!b)
        throw InputError("grid.periodic: " + show(*a) + "; allowed: an array of 3 booleans");
      g.periodic[i] = b->get();
    }
  }
  return g;
}

TimeSpec read_time(const Tab &root) {
  const auto *tt = root.table("time");
  if (!tt)
    root.missing("time", "a [time] table with duration");
  const Tab t(*tt, "time");
  t.allow({"duration", "dt", "dt_fraction"});
  TimeSpec ts;
  ts.duration = t.number("duration", "the simulated time in s, finite and > 0");
  require_positive("time.duration", ts.duration, "s");
  if (auto dt = t.number("dt")) {
    require_positive("time.dt", *dt, "s");
    if (*dt > ts.duration)
      throw InputError("time.dt: " + num(*dt) +
                       " s; allowed: <= time.duration = " + num(ts.duration) + " s");
    ts.dt = dt;
  }
  if (auto f = t.number("dt_fraction")) {
    if (!(*f > 0 && *f <= 1))
      throw InputError("time.dt_fraction: " + num(*f) + "; allowed: in (0, 1]");
    ts.dt_fraction = *f;
  }
  return ts;
}

void read_accuracy(const Tab &root, Scene &s) {
  const auto *at = root.table("accuracy");
  if (!at)
    return;
  const Tab t(*at, "accuracy");
  t.allow({"warn", "require", "target"});
  auto misfit = [&](const std::string &k) -> std::optional<double> {
    const auto *n = t.get(k);
    if (!n)
      return std::nullopt;
    if (!n->is_number())
      wrong_type(t.key(k), *n, "a relative L2 misfit, a number in (0, 1]");
    const double v = *t.number(k);
    if (!(v > 0 && v <= 1))
      throw InputError(t.key(k) + ": " + num(v) +
                       "; allowed: a relative L2 misfit, a number in (0, 1]");
    return v;
  };
  s.accuracy.warn = misfit("warn").value_or(s.accuracy.warn);
  s.accuracy.require = misfit("require");
  s.accuracy.target = misfit("target").value_or(s.accuracy.target);
}

// [parallel] ranks = [px, py, pz]: the rank grid of an MPI run (checked
// against the number of ranks at run time, parallel/decomposition.hpp).
void read_parallel(const Tab &root, Scene &s) {
  const auto *pt = root.table("parallel");
  if (!pt)
    return;
  const Tab t(*pt, "parallel");
  t.allow({"ranks"});
  if (!t.has("ranks"))
    return;
  const auto *a = t.array("ranks");
  const std::string allowed = "; allowed: an array of 3 integers in [1, 65536] (ranks along x, "
                              "y, z; z must be 1)";
  if (a->size() != 3)
    throw InputError("parallel.ranks: " + show(*a) + allowed);
  for (int i = 0; i < 3; ++i) {
    const auto v = (*a)[i].as_integer();
    if (!v || v->get() < 1 || v->get() > 65536)
      throw InputError("parallel.ranks: " + show(*a) + allowed);
    s.parallel.ranks[i] = static_cast<int>(v->get());
  }
  if (s.parallel.ranks[2] != 1)
    throw InputError("parallel.ranks: " + show(*a) + allowed);
}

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

} // namespace

bool octahedral_pml_fits(const Scene &s) {
  return !s.model && s.regions.size() == 1 && !s.free_surface &&
         is_isotropic(s.regions[0].medium.C, 1e-9);
}

namespace {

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
    T = std::max(T, int(std::ceil((s.accuracy.target >= 0.02 ? 0.25 : 0.5) * vs / f0 /
                                  s.grid.spacing)));
  a.absorber = Absorber::Pml;
  a.thickness = std::min(T, kDefaultAbsorbingThickness);
  a.sized = true;
}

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

void read_model(const Tab &root, Scene &s, const fs::path &base_dir) {
  const auto *mt = root.table("model");
  if (!mt)
    return;
  const Tab t(*mt, "model");
  ModelSpec m;
  m.format = t.choice("format", {"hdf5", "segy"}, "hdf5");
  // The quantities of each mode (HDF5 datasets, or SEG-Y keys naming files);
  // thomsen's tilt and azimuth are optional (0 where absent).
  static const Strings modes{"scale", "isotropic", "thomsen", "cij"};
  const std::string mode = t.choice("mode", modes, "scale");
  Strings cij;
  for (int i = 1; i <= 6; ++i)
    for (int j = i; j <= 6; ++j)
      cij.push_back("c" + std::to_string(i) + std::to_string(j));
  const auto quantities = [&](const std::string &md) -> Strings {
    if (md == "scale")
      return {"vp", "rho"};
    if (md == "isotropic")
      return {"vp", "vs", "rho"};
    if (md == "thomsen")
      return {"vp0", "vs0", "rho", "epsilon", "delta", "gamma", "tilt", "azimuth"};
    Strings q = cij;
    q.push_back("rho");
    return q;
  };
  if (m.format == "segy") {
    Strings allowed{"format", "mode", "base", "axes", "spacing", "origin"},
        other{"file", "generate", "vp_range"};
    for (const auto &q : quantities(mode))
      allowed.push_back(q);
    for (const auto &md : modes)
      for (const auto &q : quantities(md))
        if (std::find(allowed.begin(), allowed.end(), q) == allowed.end() &&
            std::find(other.begin(), other.end(), q) == other.end())
          other.push_back(q);
    t.allow(allowed, "format = \"segy\", mode = \"" + mode + "\"", other);
    m.mode = mode;
    // One SEG-Y file per quantity; the reader checks their contents.
    for (const auto &q : quantities(mode)) {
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
  } else {
    Strings other{"axes", "spacing", "origin"};
    for (const auto &md : modes)
      for (const auto &q : quantities(md))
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
  m.mode = mode;
  if (m.mode == "scale") {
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
    m.base = read_medium(b, type, base_dir);
  } else if (t.has("base")) {
    throw InputError("model.base: is only used with model.mode = \"scale\" (mode is \"" + m.mode +
                     "\")");
  }
  s.model = std::move(m);
}

void read_wavelet_file(const Tab &t, SourceSpec &src, const fs::path &base_dir) {
  const std::string name = *t.string("file");
  const fs::path p = resolve(base_dir, name);
  const std::string key = t.key("file");
  std::ifstream in(p);
  if (!in)
    throw InputError(key + ": \"" + name + "\" (" + p.string() +
                     ") cannot be opened; allowed: a readable two-column text "
                     "file t[s] value");
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos)
      line.erase(h);
    std::istringstream ls(line);
    std::string a, b, extra;
    if (!(ls >> a))
      continue;
    const std::string where = key + ": \"" + name + "\" line " + std::to_string(lineno) + ": ";
    double tv = 0, vv = 0;
    try {
      size_t u1 = 0, u2 = 0;
      if (!(ls >> b) || (ls >> extra))
        throw std::invalid_argument("columns");
      tv = std::stod(a, &u1);
      vv = std::stod(b, &u2);
      if (u1 != a.size() || u2 != b.size() || !std::isfinite(tv) || !std::isfinite(vv))
        throw std::invalid_argument("number");
    } catch (const std::exception &) {
      throw InputError(where + "'" + line + "'; allowed: two finite numbers, t (s) and value");
    }
    if (!src.file_t.empty() && !(tv > src.file_t.back()))
      throw InputError(where + "t = " + num(tv) + " s after t = " + num(src.file_t.back()) +
                       " s; allowed: t strictly increasing");
    src.file_t.push_back(tv);
    src.file_v.push_back(vv);
  }
  if (src.file_t.size() < 2)
    throw InputError(key + ": \"" + name + "\" has " + std::to_string(src.file_t.size()) +
                     " samples; allowed: at least 2 lines of t (s) and value");
  src.file = p.string();
}

void read_sources(const Tab &root, Scene &s, const Geometry &geo, const fs::path &base_dir) {
  const auto list = root.tables("source");
  if (list.empty())
    throw InputError("source: missing; required: at least one [[source]] with "
                     "type, position "
                     "and wavelet");
  for (const auto &t : list) {
    SourceSpec src;
    const std::string type = t.choice("type", {"force", "moment"}, "force");
    const std::string wav = t.choice("wavelet", {"ricker", "file"}, "ricker");
    Strings allowed{"type", "position", "amplitude", "wavelet"};
    allowed.push_back(type == "force" ? "direction" : "moment");
    if (wav == "ricker")
      allowed.insert(allowed.end(), {"f0", "t0"});
    else
      allowed.push_back("file");
    t.allow(allowed, "type = \"" + type + "\", wavelet = \"" + wav + "\"",
            {"direction", "moment", "f0", "t0", "file"});
    src.position = t.vec3("position", "[x, y, z] in m");
    geo.outside_layers(t.key("position"), src.position);
    src.amplitude = t.number("amplitude").value_or(1.0);
    if (!std::isfinite(src.amplitude) || src.amplitude == 0)
      throw InputError(t.key("amplitude") + ": " + num(src.amplitude) +
                       "; allowed: finite and non-zero");
    if (type == "force") {
      src.kind = SourceSpec::Kind::PointForce;
      const Arr3 d = t.vec3("direction").value_or(src.direction);
      const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(n > 0))
        throw InputError(t.key("direction") + ": " + vec(d) + "; allowed: a non-zero vector");
      src.direction = {d[0] / n, d[1] / n, d[2] / n};
    } else {
      src.kind = SourceSpec::Kind::MomentTensor;
      const auto m = t.numbers("moment", 6);
      if (!m)
        t.missing("moment", "[Mxx, Myy, Mzz, Myz, Mxz, Mxy] for type = \"moment\"");
      bool any = false;
      for (int i = 0; i < 6; ++i) {
        src.moment[i] = (*m)[i];
        any = any || (*m)[i] != 0;
      }
      if (!any)
        throw InputError(t.key("moment") + ": " + vec(m->data(), 6) +
                         "; allowed: at least one non-zero component");
    }
    if (wav == "ricker") {
      src.wavelet = SourceSpec::Wavelet::Ricker;
      src.f0 = t.number("f0", "the Ricker peak frequency in Hz, finite and > 0");
      require_positive(t.key("f0"), src.f0, "Hz");
      if (auto t0 = t.number("t0")) {
        if (!(*t0 >= 0) || !std::isfinite(*t0))
          throw InputError(t.key("t0") + ": " + num(*t0) + " s; allowed: finite and >= 0");
        src.t0 = t0;
      }
    } else {
      src.wavelet = SourceSpec::Wavelet::File;
      if (!t.has("file"))
        t.missing("file", "a two-column text file t[s] value for wavelet = \"file\"");
      read_wavelet_file(t, src, base_dir);
    }
    s.sources.push_back(std::move(src));
  }
}

std::string index_name(const std::string &prefix, long long i, long long count) {
  const int width = std::max<int>(3, static_cast<int>(std::to_string(count - 1).size()));
  std::string n = std::to_string(i);
  return prefix + "_" + std::string(width - std::min<int>(width, n.size()), '0') + n;
}

void read_receivers(const Tab &root, Scene &s, const Geometry &geo) {
  auto name_of = [](const Tab &t, const std::string &def) {
    const std::string n = t.string("name").value_or(def);
    if (n.empty())
      throw InputError(t.key("name") + ": \"\"; allowed: a non-empty string");
    return n;
  };
  const auto singles = root.tables("receiver");
  for (size_t i = 0; i < singles.size(); ++i) {
    const Tab &t = singles[i];
    t.allow({"name", "position"});
    ReceiverSpec r;
    r.name = name_of(t, index_name("r", static_cast<long long>(i), singles.size()));
    r.position = t.vec3("position", "[x, y, z] in m");
    geo.outside_layers(t.key("position"), r.position);
    s.receivers.push_back(r);
  }
  const auto lines = root.tables("receiver_line");
  for (size_t l = 0; l < lines.size(); ++l) {
    const Tab &t = lines[l];
    t.allow({"name", "from", "to", "count"});
    const std::string name = name_of(t, "line" + std::to_string(l));
    const Arr3 a = t.vec3("from", "[x, y, z] in m");
    const Arr3 b = t.vec3("to", "[x, y, z] in m");
    geo.outside_layers(t.key("from"), a);
    geo.outside_layers(t.key("to"), b);
    const auto count = t.integer("count");
    if (!count)
      t.missing("count", "an integer >= 2");
    if (*count < 2 || *count > 1000000)
      throw InputError(t.key("count") + ": " + std::to_string(*count) +
                       "; allowed: an integer in [2, 1000000]");
    for (long long k = 0; k < *count; ++k) {
      const double f = static_cast<double>(k) / static_cast<double>(*count - 1);
      ReceiverSpec r;
      r.name = index_name(name, k, *count);
      for (int i = 0; i < 3; ++i)
        r.position[i] = a[i] + f * (b[i] - a[i]);
      s.receivers.push_back(r);
    }
  }
  const auto grids = root.tables("receiver_grid");
  for (size_t g = 0; g < grids.size(); ++g) {
    const Tab &t = grids[g];
    t.allow({"name", "origin", "step_a", "step_b", "count"});
    const std::string name = name_of(t, "grid" + std::to_string(g));
    const Arr3 o = t.vec3("origin", "[x, y, z] in m");
    const Arr3 sa = t.vec3("step_a", "[dx, dy, dz] in m");
    const Arr3 sb = t.vec3("step_b", "[dx, dy, dz] in m");
    const auto *c = t.array("count");
    if (!c)
      t.missing("count", "[na, nb], integers >= 1");
    std::array<long long, 2> n{0, 0};
    for (size_t i = 0; i < 2; ++i) {
      const auto v = c->size() == 2 ? (*c)[i].as_integer() : nullptr;
      if (!v || v->get() < 1 || v->get() > 100000)
        throw InputError(t.key("count") + ": " + show(*c) +
                         "; allowed: [na, nb], integers in [1, 100000]");
      n[i] = v->get();
    }
    for (long long i = 0; i < n[0]; ++i)
      for (long long j = 0; j < n[1]; ++j) {
        ReceiverSpec r;
        r.name = index_name(index_name(name, i, n[0]), j, n[1]);
        for (int k = 0; k < 3; ++k)
          r.position[k] = o[k] + i * sa[k] + j * sb[k];
        geo.outside_layers(t.key("origin") + " + " + std::to_string(i) + "*step_a + " +
                               std::to_string(j) + "*step_b",
                           r.position);
        s.receivers.push_back(r);
      }
  }
  std::set<std::string> names;
  for (const auto &r : s.receivers)
    if (!names.insert(r.name).second)
      throw InputError("receiver: the name \"" + r.name +
                       "\" is used twice; allowed: unique receiver names");
}

void read_snapshots(const Tab &root, Scene &s, const Geometry &geo) {
  SnapshotSpec &sn = s.snapshots;
  sn.through = s.sources.front().position;
  sn.planes = {"xy", "xz", "yz"};
  const auto *st = root.table("snapshots");
  if (!st) {
    sn.planes.clear();
    return;
  }
  const Tab t(*st, "snapshots");
  t.allow({"times", "planes", "through", "volume", "fields"});
  if (auto times = t.numbers("times", 0)) {
    for (size_t i = 0; i < times->size(); ++i) {
      const double v = (*times)[i];
      if (!(v >= 0 && v <= s.time.duration * (1 + 1e-12)))
        throw InputError("snapshots.times[" + std::to_string(i) + "]: " + num(v) +
                         " s; allowed: in [0, " + num(s.time.duration) + "] s (time.duration)");
    }
    sn.times = *times;
  }
  sn.planes = t.subset("planes", {"xy", "xz", "yz"}).value_or(sn.planes);
  if (auto p = t.vec3("through")) {
    geo.inside("snapshots.through", *p);
    sn.through = *p;
  }
  sn.volume = t.boolean("volume").value_or(false);
  sn.fields = t.subset("fields", {"ux", "uy", "uz", "vx", "vy", "vz"}).value_or(sn.fields);
}

void read_output(const Tab &root, Scene &s, const std::string &origin) {
  OutputSpec &o = s.output;
  const fs::path op(origin);
  if (op.extension() == ".toml" && !op.stem().empty())
    o.prefix = op.stem().string();
  const auto *ot = root.table("output");
  if (!ot)
    return;
  const Tab t(*ot, "output");
  t.allow({"folder", "prefix", "velocity", "receiver_every", "energy_every", "checkpoint_every",
           "checkpoint_minutes", "segy"});
  o.folder = t.string("folder").value_or(o.folder);
  if (o.folder.empty())
    throw InputError("output.folder: \"\"; allowed: a non-empty path");
  o.prefix = t.string("prefix").value_or(o.prefix);
  if (o.prefix.empty() || o.prefix.find('/') != std::string::npos)
    throw InputError("output.prefix: \"" + o.prefix +
                     "\"; allowed: a non-empty file name without '/'");
  o.velocity = t.boolean("velocity").value_or(o.velocity);
  o.segy = t.boolean("segy").value_or(o.segy);
  for (auto [key, dst] : {std::pair<const char *, int *>{"receiver_every", &o.receiver_every},
                          {"energy_every", &o.energy_every}}) {
    if (auto v = t.integer(key)) {
      if (*v < 1 || *v > 1000000000)
        throw InputError(t.key(key) + ": " + std::to_string(*v) +
                         " steps; allowed: an integer >= 1");
      *dst = static_cast<int>(*v);
    }
  }
  if (auto v = t.integer("checkpoint_every")) {
    if (*v < 0 || *v > 1000000000)
      throw InputError(t.key("checkpoint_every") + ": " + std::to_string(*v) +
                       " steps; allowed: an integer >= 0 (0: no checkpoints by step count)");
    o.checkpoint_every = static_cast<int>(*v);
  }
  if (auto v = t.number("checkpoint_minutes")) {
    if (!std::isfinite(*v) || *v < 0)
      throw InputError(t.key("checkpoint_minutes") + ": " + num(*v) +
                       " min; allowed: a number >= 0 (0: no checkpoints by wall time)");
    o.checkpoint_minutes = *v;
  }
}

// ---------------------------------------------------------------- --set

const Strings kTopKeys{"grid",      "time",     "medium",   "model",         "lattice",
                       "source",    "boundary", "receiver", "receiver_line", "receiver_grid",
                       "snapshots", "output",   "accuracy", "parallel"};

bool is_index(const std::string &s) {
  return !s.empty() && s.size() < 9 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// "source[0].f0" and "source.0.f0" both become {"source", "0", "f0"}.
Strings split_key(const std::string &key, const std::string &spec) {
  Strings out;
  std::string cur;
  auto bad = [&]() {
    throw InputError("--set '" + spec +
                     "': malformed key; allowed: dotted.key=value, e.g. "
                     "time.duration=0.1 or source[0].f0=15");
  };
  for (size_t i = 0; i < key.size(); ++i) {
    const char c = key[i];
    if (c == '.') {
      if (cur.empty() && (out.empty() || key[i - 1] != ']'))
        bad();
      if (!cur.empty())
        out.push_back(cur);
      cur.clear();
    } else if (c == '[') {
      if (!cur.empty())
        out.push_back(cur);
      cur.clear();
      const size_t close = key.find(']', i);
      if (close == std::string::npos)
        bad();
      out.push_back(key.substr(i + 1, close - i - 1));
      if (!is_index(out.back()))
        bad();
      i = close;
    } else if (c != ' ' && c != '\t') {
      cur += c;
    }
  }
  if (!cur.empty())
    out.push_back(cur);
  if (out.empty() || key.back() == '.')
    bad();
  return out;
}

std::string display_key(const Strings &parts) {
  std::string s;
  for (const auto &p : parts)
    s += is_index(p) ? "[" + p + "]" : (s.empty() ? "" : ".") + p;
  return s;
}

// Parses the value as TOML; bare words become strings.
toml::table parse_value(const std::string &value) {
  try {
    toml::table t = toml::parse("k = " + value);
    if (t.size() == 1 && t.contains("k"))
      return t;
  } catch (const toml::parse_error &) {
  }
  toml::table t;
  t.insert("k", value);
  return t;
}

// Applies one override in place; returns the key in message form.
std::string apply_override(toml::table &root, const std::string &spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos)
    throw InputError("--set '" + spec +
                     "': no '='; allowed: dotted.key=value, e.g. "
                     "time.duration=0.1");
  std::string value = spec.substr(eq + 1);
  while (!value.empty() && std::isspace(static_cast<unsigned char>(value.front())))
    value.erase(0, 1);
  while (!value.empty() && std::isspace(static_cast<unsigned char>(value.back())))
    value.pop_back();
  const Strings parts = split_key(spec.substr(0, eq), spec);
  if (is_index(parts[0]))
    throw InputError("--set '" + spec + "': the key cannot start with an index");
  toml::table vt = parse_value(value);
  toml::node &val = *vt.get("k");

  toml::node *cur = &root;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string &p = parts[i];
    const bool last = i + 1 == parts.size();
    const std::string here = display_key(Strings(parts.begin(), parts.begin() + i + 1));
    if (auto *t = cur->as_table()) {
      if (is_index(p))
        throw InputError(here + ": --set '" + spec + "' indexes a table; allowed: " +
                         display_key(Strings(parts.begin(), parts.begin() + i)) + ".KEY=value");
      if (last) {
        val.visit([&](auto &v) { t->insert_or_assign(p, v); });
        break;
      }
      toml::node *next = t->get(p);
      if (!next) {
        if (i == 0 && std::find(kTopKeys.begin(), kTopKeys.end(), p) == kTopKeys.end())
          unknown_key("", p, kTopKeys);
        if (is_index(parts[i + 1]))
          throw InputError(here + ": --set '" + spec +
                           "' indexes an array the scene does not "
                           "have; add a [[" +
                           p + "]] table to the scene");
        next = t->insert_or_assign(p, toml::table{}).first->second.as_table();
      } else if (next->is_array() && !is_index(parts[i + 1])) {
        throw InputError(here + ": is an array of tables; --set '" + spec +
                         "' must name an element, e.g. " + here + "[0]." + parts[i + 1]);
      }
      cur = next;
    } else if (auto *a = cur->as_array()) {
      const size_t idx = static_cast<size_t>(std::stoul(p));
      // Only existing elements: appending would let an index typo silently
      // add, e.g., a second source.
      if (idx >= a->size())
        throw InputError(here + ": --set '" + spec + "': index " + p + " but " +
                         display_key(Strings(parts.begin(), parts.begin() + i)) + " has " +
                         std::to_string(a->size()) + " elements; allowed: 0 to " +
                         std::to_string(static_cast<long long>(a->size()) - 1));
      if (last) {
        val.visit([&](auto &v) { a->replace(a->cbegin() + idx, v); });
        break;
      }
      cur = &(*a)[idx];
      if (!cur->is_table() && !cur->is_array())
        throw InputError(here + ": is " + type_name(*cur) + "; --set '" + spec +
                         "' cannot set a key inside it");
    } else {
      throw InputError(display_key(Strings(parts.begin(), parts.begin() + i)) + ": is " +
                       type_name(*cur) + "; --set '" + spec + "' cannot set a key inside it");
    }
  }
  return display_key(parts);
}

Scene parse_table(toml::table &doc, const std::string &origin, const fs::path &base_dir) {
  const Tab root(doc, "");
  root.allow(kTopKeys);
  Scene s;
  s.path = origin;
  Geometry geo;
  s.grid = geo.grid = read_grid(root);
  s.time = read_time(root);
  read_boundary(root, s);
  read_media(root, s, base_dir);
  read_model(root, s, base_dir);
  read_accuracy(root, s); // the default layers follow accuracy.target
  size_default_layers(doc, s);
  check_layers_fit(s);
  geo.abs = s.absorbing;
  if (s.regions.empty() && !s.model)
    throw InputError("medium: missing; required: at least one [[medium]] or a [model]");
  if (!s.model)
    check_coverage(s, geo);
  if (const auto *lt = root.table("lattice")) {
    const Tab t(*lt, "lattice");
    t.allow({"representation", "precision", "kernel"});
    s.representation =
        t.choice("representation", {"auto", "uniform", "scaled", "indexed", "full"}, "auto");
    s.precision = t.choice("precision", {"float", "double"}, "float");
    s.kernel = t.choice("kernel", {"auto", "portable", "host"}, "auto");
  }
  read_sources(root, s, geo, base_dir);
  read_receivers(root, s, geo);
  read_snapshots(root, s, geo);
  read_output(root, s, origin);
  read_parallel(root, s);
  return s;
}

Scene parse_impl(const std::string &text, const std::string &origin,
                 const std::vector<std::string> &overrides, const fs::path &base_dir) {
  toml::table doc;
  try {
    doc = toml::parse(text, origin);
  } catch (const toml::parse_error &e) {
    const auto &b = e.source().begin;
    throw InputError(origin + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                     ": malformed TOML (line " + std::to_string(b.line) + ", column " +
                     std::to_string(b.column) + "): " + std::string(e.description()));
  }
  std::vector<std::pair<std::string, std::string>> applied; // key, spec
  for (const auto &o : overrides) {
    try {
      applied.emplace_back(apply_override(doc, o), o);
    } catch (const InputError &e) {
      const std::string msg = e.what();
      if (msg.find("--set") != std::string::npos)
        throw;
      throw InputError(msg + " (from --set '" + o + "')");
    }
  }
  try {
    return parse_table(doc, origin, base_dir);
  } catch (const InputError &e) {
    // Say when the offending value came from the command line.
    const std::string msg = e.what();
    for (auto [key, spec] : applied) {
      // An element of an inline array is reported as the whole array.
      while (key.back() == ']' && msg.rfind(key, 0) != 0)
        key.erase(key.rfind('['));
      if (msg.rfind(key, 0) == 0 && msg.size() > key.size() &&
          std::string(":.[ ").find(msg[key.size()]) != std::string::npos)
        throw InputError(msg + " (from --set '" + spec + "')");
    }
    throw;
  }
}

} // namespace

Scene load_scene(const std::string &path, const std::vector<std::string> &overrides) {
  std::ifstream in(path);
  if (!in)
    throw InputError("scene: cannot open \"" + path + "\"");
  std::ostringstream text;
  text << in.rdbuf();
  // Files a scene names are relative to the scene's own folder.
  return parse_impl(text.str(), path, overrides, fs::path(path).parent_path());
}

Scene parse_scene(const std::string &toml_text, const std::string &origin,
                  const std::vector<std::string> &overrides) {
  return parse_impl(toml_text, origin, overrides, fs::path());
}

} // namespace dlm
