// The scene file's TOML fields, read with clear errors (toml_fields.hpp).
#include "dlm/scene/toml_fields.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace dlm::scene_file {
namespace {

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

} // namespace

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string join(const Strings &v, const std::string &sep) {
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

std::string dotted(const std::string &prefix, const std::string &key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// "grid.spacng: unknown key; did you mean grid.spacing?" -- or the list of
// allowed keys when nothing is close.
[[noreturn]] void unknown_key(const std::string &prefix, const std::string &key,
                              const Strings &allowed, const std::string &context) {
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

void Tab::allow(const Strings &allowed, const std::string &context, const Strings &other) const {
  auto in = [](const Strings &v, const std::string &k) {
    return std::find(v.begin(), v.end(), k) != v.end();
  };
  for (auto &&[k, v] : t_) {
    (void)v;
    const std::string ks(k.str());
    if (in(allowed, ks))
      continue;
    if (in(other, ks))
      throw InputError(key(ks) + ": not used with " + context + "; allowed keys: " + join(allowed));
    unknown_key(path_, ks, allowed, context);
  }
}

void Tab::missing(const std::string &k, const std::string &what) const {
  throw InputError(key(k) + ": missing; required: " + what);
}

std::optional<double> Tab::number(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return std::nullopt;
  if (auto i = n->as_integer())
    return static_cast<double>(i->get());
  if (auto f = n->as_floating_point())
    return f->get();
  wrong_type(key(k), *n, "a number");
}

double Tab::number(const std::string &k, const std::string &what) const {
  if (auto v = number(k))
    return *v;
  missing(k, what);
}

std::optional<long long> Tab::integer(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return std::nullopt;
  if (auto i = n->as_integer())
    return i->get();
  wrong_type(key(k), *n, "an integer");
}

std::optional<bool> Tab::boolean(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return std::nullopt;
  if (auto b = n->as_boolean())
    return b->get();
  wrong_type(key(k), *n, "true or false");
}

std::optional<std::string> Tab::string(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return std::nullopt;
  if (auto s = n->as_string())
    return s->get();
  wrong_type(key(k), *n, "a string");
}

std::string Tab::choice(const std::string &k, const Strings &allowed,
                        const std::string &def) const {
  const auto s = string(k);
  if (!s)
    return def;
  if (std::find(allowed.begin(), allowed.end(), *s) == allowed.end())
    throw InputError(key(k) + ": \"" + *s + "\" is not allowed; allowed: " + quoted(allowed));
  return *s;
}

const toml::array *Tab::array(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return nullptr;
  if (auto a = n->as_array())
    return a;
  wrong_type(key(k), *n, "an array");
}

std::optional<std::vector<double>> Tab::numbers(const std::string &k, size_t n) const {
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

std::optional<Arr3> Tab::vec3(const std::string &k) const {
  const auto v = numbers(k, 3);
  if (!v)
    return std::nullopt;
  return Arr3{(*v)[0], (*v)[1], (*v)[2]};
}

Arr3 Tab::vec3(const std::string &k, const std::string &what) const {
  if (auto v = vec3(k))
    return *v;
  missing(k, what);
}

std::optional<Strings> Tab::strings(const std::string &k) const {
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

std::optional<Strings> Tab::subset(const std::string &k, const Strings &allowed) const {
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

const toml::table *Tab::table(const std::string &k) const {
  const auto *n = get(k);
  if (!n)
    return nullptr;
  if (auto t = n->as_table())
    return t;
  wrong_type(key(k), *n, "a table");
}

std::vector<Tab> Tab::tables(const std::string &k) const {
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

void require_positive(const std::string &key, double v, const std::string &unit) {
  if (!(v > 0) || !std::isfinite(v))
    throw InputError(key + ": " + num(v) + (unit.empty() ? "" : " " + unit) +
                     "; allowed: finite and > 0");
}

std::filesystem::path resolve(const std::filesystem::path &base_dir, const std::string &file) {
  const std::filesystem::path p(file);
  return p.is_absolute() || base_dir.empty() ? p : base_dir / p;
}

} // namespace dlm::scene_file
