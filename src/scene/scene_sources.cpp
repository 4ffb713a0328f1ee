// [[source]] (with a wavelet file) and the receivers: [[receiver]],
// [[receiver_line]], [[receiver_grid]] (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace dlm::scene_file {

namespace fs = std::filesystem;

namespace {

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

std::string index_name(const std::string &prefix, long long i, long long count) {
  const int width = std::max<int>(3, static_cast<int>(std::to_string(count - 1).size()));
  std::string n = std::to_string(i);
  return prefix + "_" + std::string(width - std::min<int>(width, n.size()), '0') + n;
}

} // namespace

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

} // namespace dlm::scene_file
