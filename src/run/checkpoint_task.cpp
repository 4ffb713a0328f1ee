#include "dlm/run/checkpoint_task.hpp"

#include "dlm/io/gather.hpp"
#include "dlm/io/parallel_volume.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/on_root.hpp"
#include "dlm/run/whole_field.hpp"

#include <fmt/format.h>

#include <cstring>
#include <filesystem>
#include <ostream>
#include <sstream>

namespace dlm {

std::string scene_key(const Scene &scene, const SceneMedium &sm, double dt, long nsteps,
                      int scalar_bytes) {
  const GridSpec &g = scene.grid;
  std::string k =
      fmt::format("scalar={};representation={};points={};spacing={:.17g};origin={:.17g};"
                  "periodic={};dt={:.17g};steps={};dt_max={:.17g};vp_max={:.17g};"
                  "media={};free_surface={};",
                  scalar_bytes, to_string(sm.sites.rep), fmt::join(g.points, ","), g.spacing,
                  fmt::join(g.origin, ","), fmt::join(g.periodic, ","), dt, nsteps, sm.dt_max,
                  sm.vp_max, sm.summary, scene.free_surface);
  k += fmt::format("absorber={},{:.17g};",
                   scene.absorbing.absorber == Absorber::Pml ? "pml" : "sponge",
                   scene.absorbing.reflection);
  k += fmt::format("absorbing={},{:.17g},{};", scene.absorbing.thickness, scene.absorbing.strength,
                   fmt::join(scene.absorbing.faces, ","));
  for (std::size_t q = 0; q < scene.sources.size(); ++q) {
    const SourceSpec &src = scene.sources[q];
    k +=
        fmt::format("source{}={:.17g},{:.17g},{},{:.17g},{:.17g};", q, fmt::join(src.position, ","),
                    src.amplitude, int(src.wavelet), src.f0, src.t0.value_or(-1.0));
  }
  k += fmt::format("receivers={};receiver_every={};energy_every={};", scene.receivers.size(),
                   scene.output.receiver_every, scene.output.energy_every);
  for (std::size_t q = 0; q < scene.receivers.size(); ++q)
    k += fmt::format("receiver{}={:.17g};", q, fmt::join(scene.receivers[q].position, ","));
  k += fmt::format("snapshots={:.17g}|{}|{}|{:.17g}|{};", fmt::join(scene.snapshots.times, ","),
                   fmt::join(scene.snapshots.planes, ","), fmt::join(scene.snapshots.fields, ","),
                   fmt::join(scene.snapshots.through, ","), scene.snapshots.volume);
  return k;
}

std::string key_difference(const std::string &a, const std::string &b) {
  std::size_t p = 0;
  while (p < a.size() && p < b.size()) {
    const std::size_t ea = a.find(';', p), eb = b.find(';', p);
    const std::string ia = a.substr(p, ea - p), ib = b.substr(p, eb - p);
    if (ia != ib)
      return "checkpoint " + ia + ", this scene " + ib;
    if (ea == std::string::npos || eb == std::string::npos)
      break;
    p = ea + 1;
  }
  return "checkpoint " + a.substr(p) + ", this scene " + b.substr(p);
}

namespace {

// A checkpoint `c` read from `restart` continues this scene, or InputError.
void check_checkpoint(const Checkpoint &c, const std::string &restart, const std::string &key,
                      const FccLayout &Lg, long nsteps, std::size_t nr3, int samples,
                      std::size_t scalar_bytes) {
  const std::string where = "restart: checkpoint '" + restart + "'";
  if (c.scalar_bytes != int(scalar_bytes))
    throw InputError(fmt::format("{} holds {}-byte scalars; allowed: a checkpoint of this scene "
                                 "at precision = \"{}\" ({}-byte scalars)",
                                 where, c.scalar_bytes, scalar_bytes == 4 ? "float" : "double",
                                 scalar_bytes));
  if (c.dims != std::array<long long, 3>{Lg.nx, Lg.ny, Lg.nz} ||
      c.padded_size != (long long)Lg.padded_size())
    throw InputError(fmt::format("{} has grid points [{}]; allowed: a checkpoint of this scene "
                                 "(grid points [{}, {}, {}])",
                                 where, fmt::join(c.dims, ", "), Lg.nx, Lg.ny, Lg.nz));
  if (c.scene_key != key)
    throw InputError(where + " was written for a different scene (" + c.scene + ": " +
                     key_difference(c.scene_key, key) +
                     "); allowed: a checkpoint of the same scene (only output.folder, "
                     "output.prefix and the checkpoint keys may change)");
  if (c.step < 0 || c.step > nsteps)
    throw InputError(
        fmt::format("{} is at step {}; allowed: 0 .. {} steps", where, c.step, nsteps));
  if (std::size_t(c.rec_rows) != nr3 || (nr3 > 0 && c.rec_cols != samples))
    throw InputError(fmt::format("{} holds receiver samples [{}][{}]; allowed: [{}][{}]", where,
                                 c.rec_rows, c.rec_cols, nr3, samples));
}

} // namespace

template <class Scalar, class Space>
CheckpointTask<Scalar, Space>::CheckpointTask(const Scene &scene, const SceneMedium &sm,
                                              const RankBox &box, double dt, long nsteps,
                                              Engine<Scalar, Space> &eng,
                                              Receivers<Scalar, Space> &receivers,
                                              Snapshots<Scalar, Space> &snapshots,
                                              EnergyCheck &energy)
    : scene_(scene), box_(box), nsteps_(nsteps), eng_(eng), receivers_(receivers),
      snapshots_(snapshots), energy_(energy),
      key_(scene_key(scene, sm, dt, nsteps, int(sizeof(Scalar)))),
      path_((std::filesystem::path(scene.output.folder) / (scene.output.prefix + ".checkpoint.h5"))
                .string()),
      every_(scene.output.checkpoint_every), seconds_(60.0 * scene.output.checkpoint_minutes) {}

template <class Scalar, class Space>
void CheckpointTask<Scalar, Space>::after_step(long done, double el, int sig, std::ostream &log) {
  // Ranks decide together: rank 0's clock (the signal is decided already).
  bool due = seconds_ > 0 && el - last_ >= seconds_;
  if (box_.sub && seconds_ > 0)
    due = broadcast_double(due ? 1.0 : 0.0, 0) != 0.0;
  if ((every_ > 0 && done % every_ == 0) || due || sig != 0) {
    write(done);
    last_ = el;
    log << fmt::format("  checkpoint at step {}: {}\n", done, path_);
  }
}

// The state arrays as raw bytes of Scalar, in a fixed order.
template <class Scalar, class Space> void CheckpointTask<Scalar, Space>::write(long n) {
  const FccLayout &Lg = box_.Lg;
  const bool parallel_out = snapshots_.parallel();
  Checkpoint c;
  c.step = n;
  c.scalar_bytes = int(sizeof(Scalar));
  c.dims = {Lg.nx, Lg.ny, Lg.nz};
  c.padded_size = (long long)Lg.padded_size();
  c.snap_index = snapshots_.index();
  c.blowup_reference = energy_.reference();
  c.scene_key = key_;
  c.scene = scene_.path;
  auto &st = eng_.state();
  const std::array<typename Engine<Scalar, Space>::Field *, 6> f{&st.ux, &st.uy, &st.uz,
                                                                 &st.px, &st.py, &st.pz};
  // Written by every rank (parallel HDF5): the state and the volume
  // snapshots are left out here, and each rank writes its box below.
  std::array<std::vector<unsigned char>, 6> rows;
  for (int q = 0; q < 6; ++q) {
    if (parallel_out) {
      const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), *f[q]);
      rows[q] = box_rows(h.data(), box_.L, sizeof(Scalar));
      continue;
    }
    const HostField<Scalar, Space> h = whole_field<Scalar, Space>(*f[q], box_);
    const auto *b = reinterpret_cast<const unsigned char *>(h.data());
    c.state[q].assign(b, b + h.extent(0) * sizeof(Scalar));
  }
  if (!receivers_.empty()) {
    auto rec = receivers_.gathered();
    c.rec_rows = (long long)rec.extent(0);
    c.rec_cols = (long long)rec.extent(1);
    const auto *b = reinterpret_cast<const unsigned char *>(rec.data());
    c.recorded.assign(b, b + rec.extent(0) * rec.extent(1) * sizeof(Scalar));
  }
  {
    const std::vector<Scalar> m = eng_.absorber_memory(); // collective: rank 0's is the whole
    const auto *b = reinterpret_cast<const unsigned char *>(m.data());
    c.absorber.assign(b, b + m.size() * sizeof(Scalar));
  }
  if (!parallel_out) {
    c.snapshots = snapshots_.taken();
    on_root(box_.root, [&] { write_checkpoint(path_, c); });
    return;
  }
  write_boxes(c, rows);
}

// Rank 0 writes the file without the boxes, every rank its boxes of the
// state (`rows`) and of the volume snapshots; collective.
template <class Scalar, class Space>
void CheckpointTask<Scalar, Space>::write_boxes(
    Checkpoint &c, const std::array<std::vector<unsigned char>, 6> &rows) {
  const FccLayout &L = box_.L, &Lg = box_.Lg;
  const std::array<int, 3> &o = box_.o;
  const std::vector<SnapshotRecord> &taken = snapshots_.taken();
  // Which records are volumes (their place in rank 0's list): every
  // rank's volume parts are those, in order.
  std::string volumes;
  on_root(box_.root, [&] {
    c.snapshots = taken;
    for (std::size_t q = 0; q < c.snapshots.size(); ++q)
      if (c.snapshots[q].volume) {
        c.snapshots[q].values.clear();
        volumes += std::to_string(q) + " ";
      }
    write_checkpoint(path_, c); // stays .partial: the ranks write the rest
  });
  broadcast_string(volumes, 0);
  std::vector<DatasetPart> parts;
  const int sb = int(sizeof(Scalar));
  for (int q = 0; q < 6; ++q)
    parts.push_back(rows_part(std::string("/state/") + kCheckpointFields[q], Lg.nyp, Lg.nzh,
                              o[0] + 2, o[1] + 2, L.nx, L.ny, rows[q].data(), sb));
  std::istringstream vq(volumes);
  std::size_t mine = 0;
  for (int q; vq >> q;) {
    while (mine < taken.size() && !taken[mine].volume)
      ++mine;
    parts.push_back(rows_part("/snapshots/" + std::to_string(q) + "/values", Lg.ny, Lg.nz, o[0],
                              o[1], L.nx, L.ny, taken[mine++].values.data(), 8));
  }
  write_parts(path_ + ".partial", parts);
  // Only once every rank's part is in (an all-reduce: no rank leaves it
  // before all have entered) does the checkpoint count.
  max_over_ranks(0);
  on_root(box_.root, [&] { commit_checkpoint(path_); });
}

// Rank 0 reads and checks the checkpoint (the other ranks get an empty one);
// an InputError there is thrown on every rank.
template <class Scalar, class Space>
Checkpoint CheckpointTask<Scalar, Space>::read_checked(const std::string &file) const {
  Checkpoint c;
  std::string error;
  if (box_.root) {
    try {
      c = read_checkpoint(file);
      check_checkpoint(c, file, key_, box_.Lg, nsteps_, 3 * receivers_.size(), receivers_.samples(),
                       sizeof(Scalar));
      const std::size_t held = eng_.absorber_memory_size() * sizeof(Scalar);
      if (c.absorber.size() != held)
        throw InputError(fmt::format(
            "restart: checkpoint '{}' holds {} values of a PML's memory and this run's layers "
            "({}) hold {}; allowed: a checkpoint of the same scene with the same layers",
            file, c.absorber.size() / sizeof(Scalar), eng_.absorber(), held / sizeof(Scalar)));
    } catch (const InputError &e) {
      error = e.what();
    }
  }
  broadcast_string(error, 0);
  if (!error.empty())
    throw InputError(error);
  return c;
}

// Every rank takes its box of the state, its receivers' samples and the
// PML's memory; collective.
template <class Scalar, class Space>
void CheckpointTask<Scalar, Space>::restore_state(Checkpoint &c) {
  auto &st = eng_.state();
  const std::array<typename Engine<Scalar, Space>::Field *, 6> f{&st.ux, &st.uy, &st.uz,
                                                                 &st.px, &st.py, &st.pz};
  for (int q = 0; q < 6; ++q) {
    broadcast_bytes(c.state[q], 0);
    auto h = Kokkos::create_mirror_view(*f[q]);
    box_of_state(c.state[q].data(), box_.Lg, box_.L, box_.o, sizeof(Scalar), h.data());
    Kokkos::deep_copy(*f[q], h);
  }
  if (!receivers_.empty()) {
    broadcast_bytes(c.recorded, 0);
    receivers_.restore(c.recorded);
  }
  if (box_.sub && eng_.absorber_memory_size() > 0)
    broadcast_bytes(c.absorber, 0);
  if (!c.absorber.empty()) {
    std::vector<Scalar> m(c.absorber.size() / sizeof(Scalar));
    std::memcpy(m.data(), c.absorber.data(), c.absorber.size());
    eng_.set_absorber_memory(m);
  }
}

template <class Scalar, class Space>
long CheckpointTask<Scalar, Space>::restart(const std::string &file, std::ostream &log) {
  Checkpoint c = read_checked(file);
  restore_state(c);
  std::vector<double> head{double(c.step), c.blowup_reference, double(c.snap_index)};
  head = {broadcast_double(head[0], 0), broadcast_double(head[1], 0), broadcast_double(head[2], 0)};
  c.step = long(head[0]);
  eng_.set_step(c.step);
  energy_.set_reference(head[1]);
  snapshots_.restore(c.snapshots, int(head[2]));
  log << fmt::format("restart: from step {} (t = {:.4f} s) of {}\n", c.step, eng_.time(), file);
  return c.step;
}

template class CheckpointTask<float, Kokkos::DefaultExecutionSpace>;
template class CheckpointTask<double, Kokkos::DefaultExecutionSpace>;

} // namespace dlm
