// A run's snapshots: planes and volumes of u and v at the step nearest each
// requested time, written by rank 0 (planes, gathered volumes) or by every
// rank, its own box (volumes through parallel HDF5). The records are kept
// for checkpoints, so that a restarted run writes them again.
#pragma once

#include "dlm/engine/engine.hpp"
#include "dlm/io/checkpoint.hpp"
#include "dlm/io/output.hpp"
#include "dlm/run/rank_box.hpp"
#include "dlm/run/whole_field.hpp"
#include "dlm/scene/scene.hpp"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dlm {

// Cubic-grid value at (i, j, k): the site itself, or for a point of odd
// parity the mean of its (up to 6) face neighbours, which are sites. In
// double: the output stores it in the run's own precision.
// (i, j, k) in the whole grid G; u on the layout L of the box from `o` (its
// halo filled), or on G itself.
template <class H>
double cubic_value(const FccLayout &L, const H &u, int i, int j, int k, const FccLayout &G,
                   const std::array<int, 3> &o = {0, 0, 0}) {
  if (((i + j + k) & 1) == 0)
    return double(u(L.index(i - o[0], j - o[1], FccLayout::m_of(k))));
  double sum = 0;
  int n = 0;
  const int c[3] = {i, j, k}, np[3] = {G.nx, G.ny, G.nz};
  for (int ax = 0; ax < 3; ++ax)
    for (int s : {-1, 1}) {
      int q[3] = {c[0], c[1], c[2]};
      q[ax] += s;
      if (q[ax] < 0 || q[ax] >= np[ax])
        continue;
      sum += u(L.index(q[0] - o[0], q[1] - o[1], FccLayout::m_of(q[2])));
      ++n;
    }
  return sum / n;
}

template <class Scalar, class Space> class Snapshots {
public:
  using Field = typename Engine<Scalar, Space>::Field;
  // `out`: the output, open on rank 0 (empty elsewhere); `partial`: its
  // path, on every rank.
  Snapshots(const Scene &scene, const RankBox &box, double dt, Engine<Scalar, Space> &eng,
            std::optional<RunOutput> &out, const std::string &partial);
  // A snapshot is taken at step n.
  bool due(long n) const { return at_.count(n) > 0; }
  // Takes it, at model time t; collective.
  void take(double t);
  // Volumes written by every rank (parallel HDF5) rather than gathered.
  bool parallel() const { return parallel_; }
  // The records so far: at rank 0 every record, on the other ranks (when
  // parallel()) their volume parts, [L.nx][L.ny][nz], in the same order.
  const std::vector<SnapshotRecord> &taken() const { return taken_; }
  int index() const { return index_; } // the next snapshot's
  // A checkpoint's records (every rank's `records` read at rank 0) written
  // again, and the next index; collective.
  void restore(std::vector<SnapshotRecord> &records, int index);

private:
  // u and v = (u(t) - u(t - dt)) / dt per component.
  struct Fields {
    HostField<Scalar, Space> u[3], v[3];
    const HostField<Scalar, Space> &operator()(const std::string &name) const {
      return name[0] == 'v' ? v[name[1] - 'x'] : u[name[1] - 'x'];
    }
  };
  template <class Get> Fields fields(Get &&get) const;
  std::vector<double> gather_points(const HostField<Scalar, Space> &f,
                                    const std::vector<std::array<int, 3>> &pts) const;
  std::vector<double> coords(int ax) const;
  void take_planes(const Fields &F, double t);
  void take_volume(const Fields &F, double t);
  void emit(SnapshotRecord r);
  void emit_volume_part(SnapshotRecord r);

  const Scene &scene_;
  const RankBox &box_;
  double dt_;
  Engine<Scalar, Space> &eng_;
  std::optional<RunOutput> &out_;
  const std::string &partial_;
  std::map<long, std::vector<int>> at_; // step -> the requested times' indices
  int index_ = 0;
  std::vector<SnapshotRecord> taken_;
  bool parallel_ = false, want_v_ = false;
};

} // namespace dlm
