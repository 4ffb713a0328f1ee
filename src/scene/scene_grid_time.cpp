// [grid], [time], [accuracy] and [parallel] (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <algorithm>
#include <cmath>

namespace dlm::scene_file {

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

} // namespace dlm::scene_file
