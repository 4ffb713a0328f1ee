// HDF5 output of a run (receivers and snapshots) and the XDMF file that lets
// ParaView open the snapshots. Implemented in src/io/output.cpp.
#pragma once

#include <string>
#include <vector>

namespace dlm {

// Schema (all lengths in m, times in s, displacement in m, velocity in m/s):
//   /                       attributes: dlm_version, scene, complete (0 until
//                           finish(); 1 after), plus those set with attribute()
//   /receivers/names        [nr] strings
//   /receivers/positions    [nr][3]
//   /receivers/time         [nt]
//   /receivers/displacement [nr][3][nt]
//   /receivers/velocity     [nr][3][nt] (optional)
//   /snapshots/<plane>/<field>/<index>  2-D [na][nb] (plane "xy": a=x, b=y ...)
//                           attributes: time, units, plane, through (m)
//   /snapshots/<plane>/coord_a, coord_b  1-D coordinates of the plane's axes
//   /snapshots/volume/<field>/<index>   3-D [nx][ny][nz] on the cubic grid
//   /snapshots/volume/coord_x, coord_y, coord_z
// Receiver traces and snapshots are stored in the precision they are given
// in: float32 from the std::vector<float> overloads, float64 from the
// std::vector<double> ones (a run in double precision), and the XDMF names
// each snapshot's precision (4 or 8 bytes).
// The file is written as PREFIX.h5.partial and renamed to PREFIX.h5 only by
// finish(), after `complete` is set to 1: a killed run never leaves a file
// that passes for complete. A failed write throws OutputError
// (io/disk_space.hpp) naming the file, the bytes and the free space; beside
// the file, PREFIX.h5.reserve holds a little space for HDF5's last flush
// should the disk fill up, and is deleted when the file is closed.
class RunOutput {
public:
  // Throws InputError naming the folder if it cannot be created or written.
  RunOutput(const std::string &folder, const std::string &prefix);
  ~RunOutput();
  RunOutput(const RunOutput &) = delete;
  RunOutput &operator=(const RunOutput &) = delete;

  void attribute(const std::string &name, const std::string &value);
  void attribute(const std::string &name, double value);

  // values: row-major [coord_a.size()][coord_b.size()]
  void snapshot_plane(const std::string &plane, double through, const std::string &field, int index,
                      double time, const std::vector<double> &coord_a,
                      const std::vector<double> &coord_b, const std::vector<float> &values);
  void snapshot_plane(const std::string &plane, double through, const std::string &field, int index,
                      double time, const std::vector<double> &coord_a,
                      const std::vector<double> &coord_b, const std::vector<double> &values);
  // values: row-major [nx][ny][nz]
  void snapshot_volume(const std::string &field, int index, double time,
                       const std::vector<double> &x, const std::vector<double> &y,
                       const std::vector<double> &z, const std::vector<float> &values);
  void snapshot_volume(const std::string &field, int index, double time,
                       const std::vector<double> &x, const std::vector<double> &y,
                       const std::vector<double> &z, const std::vector<double> &values);

  // A volume snapshot for the ranks to write (io/parallel_volume.hpp): the
  // dataset is created, its space allocated and never filled, and its path
  // returned; `bytes`: 4 (float32) or 8 (float64). Then suspend() closes the
  // file for the ranks' writes and resume() opens it again.
  std::string volume_dataset(const std::string &field, int index, double time,
                             const std::vector<double> &x, const std::vector<double> &y,
                             const std::vector<double> &z, int bytes);
  void suspend();
  void resume();
  // Writes what HDF5 holds in memory to the file: a full disk shows here,
  // as an OutputError, and not only when the file is closed. `what` and
  // `bytes`: what was written since the last flush, for the message.
  void flush(const std::string &what = "", double bytes = 0);

  // displacement/velocity: row-major [names.size()][3][time.size()]; velocity may be empty
  void receivers(const std::vector<std::string> &names, const std::vector<double> &positions,
                 const std::vector<double> &time, const std::vector<float> &displacement,
                 const std::vector<float> &velocity);
  void receivers(const std::vector<std::string> &names, const std::vector<double> &positions,
                 const std::vector<double> &time, const std::vector<double> &displacement,
                 const std::vector<double> &velocity);

  // Marks complete, closes, renames PREFIX.h5.partial -> PREFIX.h5 and writes
  // PREFIX.xdmf for the snapshots. Returns the final .h5 path.
  std::string finish();

  const std::string &partial_path() const;

private:
  struct Impl;
  Impl *impl_;
};

} // namespace dlm
