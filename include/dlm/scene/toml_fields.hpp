// Reading the scene file's TOML tables with clear errors: each message names
// the key by its dotted path, the value as written and what is allowed
// (docs/scenes.md). Only src/scene/ includes it: toml++ stays out of the
// engine's translation units (nvcc's front end rejects it).
#pragma once

#include "dlm/core/medium.hpp" // InputError

#include <toml++/toml.h>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dlm::scene_file {

using Strings = std::vector<std::string>;
using Arr3 = std::array<double, 3>;

// Numbers and lists as messages print them.
std::string num(double v);
std::string join(const Strings &v, const std::string &sep = ", ");
std::string quoted(const Strings &v);
std::string vec(const double *v, int n);
std::string vec(const Arr3 &v);

// The value as it would read in the scene file, shortened for messages.
std::string show(const toml::node &n);
// "a string", "an integer", ...
std::string type_name(const toml::node &n);
[[noreturn]] void wrong_type(const std::string &key, const toml::node &n,
                             const std::string &allowed);

std::string dotted(const std::string &prefix, const std::string &key);
// "grid.spacng: unknown key; did you mean grid.spacing?" -- or the list of
// allowed keys when nothing is close.
[[noreturn]] void unknown_key(const std::string &prefix, const std::string &key,
                              const Strings &allowed, const std::string &context = "");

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
             const Strings &other = {}) const;

  [[noreturn]] void missing(const std::string &k, const std::string &what) const;

  std::optional<double> number(const std::string &k) const;
  double number(const std::string &k, const std::string &what) const;
  std::optional<long long> integer(const std::string &k) const;
  std::optional<bool> boolean(const std::string &k) const;
  std::optional<std::string> string(const std::string &k) const;
  // A string from a fixed set; the message lists the allowed values.
  std::string choice(const std::string &k, const Strings &allowed, const std::string &def) const;
  const toml::array *array(const std::string &k) const;
  // A fixed-length array of finite numbers (n == 0: any length).
  std::optional<std::vector<double>> numbers(const std::string &k, size_t n) const;
  std::optional<Arr3> vec3(const std::string &k) const;
  Arr3 vec3(const std::string &k, const std::string &what) const;
  std::optional<Strings> strings(const std::string &k) const;
  // A subset of `allowed`, without repeats.
  std::optional<Strings> subset(const std::string &k, const Strings &allowed) const;
  const toml::table *table(const std::string &k) const;
  // [[name]]: an array of tables.
  std::vector<Tab> tables(const std::string &k) const;

private:
  const toml::table &t_;
  std::string path_;
};

void require_positive(const std::string &key, double v, const std::string &unit);

// A file the scene names, relative to the scene's folder (base_dir) unless
// absolute.
std::filesystem::path resolve(const std::filesystem::path &base_dir, const std::string &file);

} // namespace dlm::scene_file
