#include "dlm/run/snapshots.hpp"

#include "dlm/io/gather.hpp"
#include "dlm/io/parallel_volume.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/in_precision.hpp"
#include "dlm/run/on_root.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace dlm {

template <class Scalar, class Space>
Snapshots<Scalar, Space>::Snapshots(const Scene &scene, const RankBox &box, double dt,
                                    Engine<Scalar, Space> &eng, std::optional<RunOutput> &out,
                                    const std::string &partial)
    : scene_(scene), box_(box), dt_(dt), eng_(eng), out_(out), partial_(partial) {
  // At the nearest step to each requested time.
  for (std::size_t q = 0; q < scene.snapshots.times.size(); ++q)
    at_[std::lround(scene.snapshots.times[q] / dt)].push_back(int(q));
  parallel_ = box.sub && parallel_hdf5();
  for (const auto &f : scene.snapshots.fields)
    want_v_ = want_v_ || f[0] == 'v';
}

// From `get`: the whole grid at rank 0 (whole_field), or this rank's box
// with its halo.
template <class Scalar, class Space>
template <class Get>
typename Snapshots<Scalar, Space>::Fields Snapshots<Scalar, Space>::fields(Get &&get) const {
  using HostField = HostField<Scalar, Space>;
  Fields F;
  auto &st = eng_.state();
  const Field u[3] = {st.ux, st.uy, st.uz}, pv[3] = {st.px, st.py, st.pz};
  for (int c = 0; c < 3; ++c)
    F.u[c] = get(u[c]);
  if (want_v_)
    for (int c = 0; c < 3; ++c) {
      // Always a copy: on host spaces a mirror view would alias the engine's
      // previous level, and the differences below would overwrite it.
      F.v[c] = HostField("v", F.u[c].extent(0));
      Kokkos::deep_copy(F.v[c], get(pv[c]));
      for (std::size_t q = 0; q < F.v[c].extent(0); ++q)
        F.v[c](q) = (F.u[c](q) - F.v[c](q)) / Scalar(dt_);
    }
  return F;
}

template <class Scalar, class Space>
std::vector<double> Snapshots<Scalar, Space>::coords(int ax) const {
  const GridSpec &g = scene_.grid;
  std::vector<double> c(g.points[ax]);
  for (int i = 0; i < g.points[ax]; ++i)
    c[i] = g.origin[ax] + i * g.spacing;
  return c;
}

// The values at `pts` (cubic points of the whole grid, in order) of a
// field held box by box (halo filled): each rank computes its own points,
// rank 0 puts them in order (empty on the other ranks); collective.
template <class Scalar, class Space>
std::vector<double>
Snapshots<Scalar, Space>::gather_points(const HostField<Scalar, Space> &f,
                                        const std::vector<std::array<int, 3>> &pts) const {
  std::vector<double> mine;
  for (const auto &c : pts)
    if (box_.owns(c))
      mine.push_back(cubic_value(box_.L, f, c[0], c[1], c[2], box_.Lg, box_.o));
  if (!box_.sub)
    return mine;
  std::vector<int> owner;
  for (const auto &c : pts)
    owner.push_back(owner_of(box_.sub->decomposition, c));
  const auto *b = reinterpret_cast<const unsigned char *>(mine.data());
  const auto bytes = gather_owned_items(
      std::vector<unsigned char>(b, b + mine.size() * sizeof(double)), sizeof(double), owner, true);
  std::vector<double> all(bytes.size() / sizeof(double));
  if (!all.empty())
    std::memcpy(all.data(), bytes.data(), bytes.size());
  return all;
}

// Rank 0 creates the dataset and closes the file; every rank writes its
// box; collective.
template <class Scalar, class Space>
void Snapshots<Scalar, Space>::emit_volume_part(SnapshotRecord r) {
  std::string dataset;
  on_root(box_.root, [&] {
    dataset = out_->volume_dataset(r.field, r.index, r.time, r.coord_a, r.coord_b, r.coord_c,
                                   int(sizeof(Scalar)));
    out_->suspend();
  });
  broadcast_string(dataset, 0);
  const auto values = in_precision<Scalar>(r.values);
  const FccLayout &L = box_.L;
  const std::array<int, 3> &o = box_.o;
  DatasetPart part;
  part.dataset = dataset;
  part.start = {(unsigned long long)o[0], (unsigned long long)o[1], 0};
  part.stride = {1, 1, 1};
  part.count = {(unsigned long long)L.nx, (unsigned long long)L.ny, (unsigned long long)L.nz};
  part.block = {1, 1, 1};
  part.values = values.data();
  part.bytes = int(sizeof(Scalar));
  write_parts(partial_, {part});
  if (box_.root)
    out_->resume();
  taken_.push_back(std::move(r));
}

template <class Scalar, class Space> void Snapshots<Scalar, Space>::emit(SnapshotRecord r) {
  if (r.volume)
    out_->snapshot_volume(r.field, r.index, r.time, r.coord_a, r.coord_b, r.coord_c,
                          in_precision<Scalar>(r.values));
  else
    out_->snapshot_plane(r.plane, r.through, r.field, r.index, r.time, r.coord_a, r.coord_b,
                         in_precision<Scalar>(r.values));
  taken_.push_back(std::move(r));
}

template <class Scalar, class Space>
void Snapshots<Scalar, Space>::take_planes(const Fields &F, double t) {
  const GridSpec &g = scene_.grid;
  const double a = g.spacing;
  for (const auto &plane : scene_.snapshots.planes) {
    const int n0 = plane == "yz" ? 0 : plane == "xz" ? 1 : 2; // normal axis
    const int ax_a = plane == "yz" ? 1 : 0, ax_b = plane == "xy" ? 1 : 2;
    const int c0 = std::clamp(int(std::lround((scene_.snapshots.through[n0] - g.origin[n0]) / a)),
                              0, g.points[n0] - 1);
    std::vector<std::array<int, 3>> pts;
    for (int p = 0; p < g.points[ax_a]; ++p)
      for (int q = 0; q < g.points[ax_b]; ++q) {
        std::array<int, 3> c;
        c[n0] = c0;
        c[ax_a] = p;
        c[ax_b] = q;
        pts.push_back(c);
      }
    for (const auto &f : scene_.snapshots.fields) {
      std::vector<double> v = gather_points(F(f), pts);
      on_root(box_.root, [&] {
        SnapshotRecord r;
        r.plane = plane;
        r.through = g.origin[n0] + c0 * a;
        r.field = f;
        r.index = index_;
        r.time = t;
        r.coord_a = coords(ax_a);
        r.coord_b = coords(ax_b);
        r.values = std::move(v);
        emit(std::move(r));
      });
    }
  }
}

template <class Scalar, class Space>
void Snapshots<Scalar, Space>::take_volume(const Fields &F, double t) {
  // Every rank its own box (parallel HDF5), or the whole grid at rank 0.
  const bool gathered = box_.sub && !parallel_;
  std::optional<Fields> W;
  if (gathered)
    W = fields([&](const Field &f) { return whole_field<Scalar, Space>(f, box_); });
  const FccLayout &V = parallel_ ? box_.L : box_.Lg;
  const std::array<int, 3> vo = parallel_ ? box_.o : std::array<int, 3>{0, 0, 0};
  for (const auto &f : scene_.snapshots.fields) {
    // Gathered, only rank 0 has the values (and writes them).
    auto record = [&] {
      const HostField<Scalar, Space> &h = gathered ? (*W)(f) : F(f);
      std::vector<double> v(std::size_t(V.nx) * V.ny * V.nz);
      for (int i = 0; i < V.nx; ++i)
        for (int j = 0; j < V.ny; ++j)
          for (int k = 0; k < V.nz; ++k)
            v[(std::size_t(i) * V.ny + j) * V.nz + k] =
                cubic_value(V, h, vo[0] + i, vo[1] + j, k, box_.Lg, vo);
      SnapshotRecord r;
      r.volume = true;
      r.field = f;
      r.index = index_;
      r.time = t;
      r.coord_a = coords(0);
      r.coord_b = coords(1);
      r.coord_c = coords(2);
      r.values = std::move(v);
      return r;
    };
    if (parallel_)
      emit_volume_part(record());
    else
      on_root(box_.root, [&] { emit(record()); });
  }
}

template <class Scalar, class Space> void Snapshots<Scalar, Space>::take(double t) {
  // This rank's fields; u's halo first, for the points beside the box's
  // faces (the previous level's halo is the last step's).
  if (box_.sub)
    eng_.fill_halos();
  const Fields F = fields([](const Field &f) {
    return HostField<Scalar, Space>(Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f));
  });
  take_planes(F, t);
  if (scene_.snapshots.volume)
    take_volume(F, t);
  // On disk now: a full disk shows at this snapshot, not at the end.
  on_root(box_.root, [&] {
    const GridSpec &g = scene_.grid;
    double values = 0;
    for (const auto &plane : scene_.snapshots.planes)
      values += double(plane == "yz" ? g.points[1] : g.points[0]) *
                (plane == "xy" ? g.points[1] : g.points[2]);
    if (scene_.snapshots.volume)
      values += double(g.points[0]) * g.points[1] * g.points[2];
    out_->flush(fmt::format("snapshot {} (t = {:g} s)", index_, t),
                values * double(scene_.snapshots.fields.size()) * sizeof(Scalar));
  });
  ++index_;
}

template <class Scalar, class Space>
void Snapshots<Scalar, Space>::restore(std::vector<SnapshotRecord> &records, int index) {
  if (!parallel_) {
    on_root(box_.root, [&] {
      for (auto &r : records)
        emit(std::move(r));
    });
  } else {
    // Rank 0 writes the planes again; each volume goes to every rank,
    // which writes its box of it (and keeps that for the next checkpoint).
    const long count = long(broadcast_double(double(records.size()), 0));
    for (long q = 0; q < count; ++q) {
      SnapshotRecord r = box_.root ? std::move(records[std::size_t(q)]) : SnapshotRecord{};
      if (broadcast_double(r.volume ? 1.0 : 0.0, 0) == 0.0) {
        on_root(box_.root, [&] { emit(std::move(r)); });
        continue;
      }
      std::vector<unsigned char> b;
      if (box_.root) {
        const auto *p = reinterpret_cast<const unsigned char *>(r.values.data());
        b.assign(p, p + r.values.size() * sizeof(double));
      }
      broadcast_bytes(b, 0);
      r.volume = true;
      r.values = box_of_volume(reinterpret_cast<const double *>(b.data()), box_.Lg, box_.L, box_.o);
      emit_volume_part(std::move(r));
    }
  }
  index_ = index;
}

template class Snapshots<float, Kokkos::DefaultExecutionSpace>;
template class Snapshots<double, Kokkos::DefaultExecutionSpace>;

} // namespace dlm
