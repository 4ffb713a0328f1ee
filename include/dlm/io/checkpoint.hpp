// Checkpoints of a run: everything the time loop needs to continue bit for
// bit (state arrays, receiver samples, snapshots taken so far, counters), in
// one HDF5 file written as PATH.partial and renamed. Implemented in
// src/io/checkpoint.cpp (host only, no Kokkos).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dlm {

// A snapshot already written to the run's output, kept so that a restarted
// run can emit it again.
struct SnapshotRecord {
  bool volume = false;
  std::string plane; // "xy", "xz", "yz" (planes only)
  double through = 0.0;
  std::string field;
  int index = 0;
  double time = 0.0;
  std::vector<double> coord_a, coord_b, coord_c; // coord_c: volumes only
  // In double whatever the run's precision: a float run's values are floats
  // held exactly, a double run's keep their digits.
  std::vector<double> values;
};

// Schema (root attributes: step, scalar_bytes, dims[3] = nx, ny, nz,
// padded_size, snap_index, blowup_reference, scene_key, scene):
//   /state/ux uy uz px py pz  [padded_size] in the engine's scalar
//   /receivers                [3 nr][samples] in the engine's scalar (if any)
//   /absorber                 the PML's memory variables in the engine's scalar (if any)
//   /snapshots/<q>            one dataset per SnapshotRecord, with attributes
struct Checkpoint {
  long step = 0;
  int scalar_bytes = 4;
  std::array<long long, 3> dims{0, 0, 0};
  long long padded_size = 0;
  int snap_index = 0;
  double blowup_reference = 0.0;
  std::string scene_key; // fingerprint of the scene's numbers
  std::string scene;     // path of the scene, for messages
  // Raw bytes of the six arrays, each padded_size * scalar_bytes.
  std::array<std::vector<unsigned char>, 6> state;
  long long rec_rows = 0, rec_cols = 0;
  std::vector<unsigned char> recorded; // rec_rows * rec_cols * scalar_bytes
  std::vector<unsigned char> absorber; // the PML's memory (the whole grid's), raw bytes
  std::vector<SnapshotRecord> snapshots;
};

inline const std::array<const char *, 6> kCheckpointFields{"ux", "uy", "uz", "px", "py", "pz"};

// Writes PATH.partial and renames it to PATH. Throws std::runtime_error.
// State arrays left empty, and volume records with no values, are created
// (allocated, unfilled) for the ranks to write their boxes into
// (io/parallel_volume.hpp); the file then stays PATH.partial until
// commit_checkpoint(PATH) renames it.
void write_checkpoint(const std::string &path, const Checkpoint &c);
void commit_checkpoint(const std::string &path);
// Throws InputError naming the path when it is not a dlm checkpoint.
Checkpoint read_checkpoint(const std::string &path);

} // namespace dlm
