// Disk space for a run's outputs: the free bytes of a folder's filesystem,
// the error a failed write raises, and a small reserve that lets HDF5 close
// its files after the disk filled up. Implemented in src/io/disk_space.cpp.
#pragma once

#include <stdexcept>
#include <string>

namespace dlm {

// An output that could not be written (a full disk, a vanished folder): one
// message naming the file, the bytes being written and the bytes free. The
// output stays PREFIX.h5.partial; `dlm run` exits 4.
class OutputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Bytes free to this user on the filesystem holding `path` (or, if it does
// not exist yet, its nearest existing parent folder); negative if unknown.
double free_bytes(const std::string &path);

// "N bytes (X MiB)".
std::string bytes_text(double bytes);

// The message of a failed write to `file`: `what` was being written, `bytes`
// its size (<= 0: unknown). Says "no space left" where errno or the free
// space shows it, and the bytes free on the file's filesystem. `err`: errno
// right after the failure (0: unknown).
std::string write_failure(const std::string &file, const std::string &what, double bytes, int err);

// A file of `bytes` allocated in a folder and deleted by release() (or the
// destructor): after a write failed on a full disk, deleting it leaves HDF5
// the room it needs to flush its metadata and close the file (HDF5 1.10
// cannot close a file whose final flush failed, and crashes later, in
// MPI_Finalize or at exit, trying again). Its path is PATH; a run killed with
// SIGKILL leaves it behind, like PREFIX.h5.partial.
class SpaceReserve {
public:
  SpaceReserve() = default;
  ~SpaceReserve();
  SpaceReserve(const SpaceReserve &) = delete;
  SpaceReserve &operator=(const SpaceReserve &) = delete;
  // Best effort: without the room (or fallocate) there is no reserve.
  void hold(const std::string &path, double bytes);
  void release();
  bool held() const { return !path_.empty(); }

private:
  std::string path_;
};

// The bytes a run's output reserve holds (part of the output estimate).
inline constexpr double kSpaceReserveBytes = 256.0 * 1024.0;

// Releases every reserve this process holds: called on every write failure
// before the file is closed.
void release_reserved_space();

// Whether an HDF5 file could not be closed even after the reserve went
// (close_hdf5_file, io/hdf5_handle.hpp; the parallel writes'
// collective close): HDF5 1.10 would crash retrying at exit, so `dlm run`
// then exits without finalizing. note_hdf5_unclosed() records one.
bool hdf5_unclosed();
void note_hdf5_unclosed();

} // namespace dlm
