// Scene parsing and validation (schema: docs/scenes.md, "Scene file reference").
//
// Every table's keys are checked against the keys allowed in its context
// before any value is read, so a misspelt key is reported as such (with the
// nearest valid key) rather than as a missing required one. Each table has
// its reader (scene_tables.hpp); this file reads the document, applies the
// --set overrides and calls the readers in order.
#include "dlm/scene/scene.hpp"

#include "dlm/scene/scene_tables.hpp"

#include <toml++/toml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace dlm {
namespace scene_file {

const Strings kTopKeys{"grid",      "time",     "medium",   "model",         "lattice",
                       "source",    "boundary", "receiver", "receiver_line", "receiver_grid",
                       "snapshots", "output",   "accuracy", "parallel"};

} // namespace scene_file

namespace {

namespace fs = std::filesystem;
using namespace scene_file;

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
