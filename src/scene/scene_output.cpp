// [snapshots] and [output] (scene_tables.hpp).
#include "dlm/scene/scene_tables.hpp"

#include <cmath>
#include <filesystem>

namespace dlm::scene_file {

namespace fs = std::filesystem;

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

} // namespace dlm::scene_file
