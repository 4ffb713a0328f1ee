// dlm run --set KEY=VALUE: overrides applied to the parsed TOML document
// before validation (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <algorithm>
#include <cctype>

namespace dlm::scene_file {

namespace {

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

} // namespace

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

} // namespace dlm::scene_file
