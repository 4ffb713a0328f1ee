// HDF5 identifiers, owned one way throughout io/: an Hdf5Handle closes its
// identifier (file, group, dataset, attribute, dataspace, datatype, property
// list) with the close function of its kind when it goes out of scope, so an
// exception leaks none. A file this process writes is closed by
// close_hdf5_file() instead: that close can fail on a full disk, and must
// say so. Only src/io/ includes this header (hdf5.h is a private dependency).
#pragma once

#include <hdf5.h>

#include <string>

namespace dlm {

class Hdf5Handle {
public:
  using Closer = herr_t (*)(hid_t);
  Hdf5Handle() = default;
  // A negative id (a failed call) is held but never closed.
  Hdf5Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hdf5Handle(const Hdf5Handle &) = delete;
  Hdf5Handle &operator=(const Hdf5Handle &) = delete;
  Hdf5Handle(Hdf5Handle &&o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Hdf5Handle &operator=(Hdf5Handle &&o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Hdf5Handle() { reset(); }
  // Closes now (where the order of closes matters).
  void reset() {
    if (id_ >= 0 && closer_)
      closer_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }

private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// The OutputError of a failed HDF5 call writing `file` (write_failure:
// `what`, `bytes` (<= 0: unknown), `err`, the errno right after the call).
// The reserve goes first (io/disk_space.hpp), so that the file can still be
// closed.
[[noreturn]] void throw_hdf5_write_failure(const std::string &file, const std::string &what,
                                           double bytes, int err);

// Closes an HDF5 file that this process opened alone: flushed first, and if
// that fails (a full disk) flushed again after the reserve is released, then
// closed. Returns "" or, if its data could not all be written, the message
// (write_failure, `what`, the free space before the reserve went). Should
// HDF5 fail to close it even so, hdf5_unclosed() (io/disk_space.hpp) turns
// true: HDF5 1.10 would crash retrying at exit, so `dlm run` then exits
// without finalizing.
std::string close_hdf5_file(hid_t file, const std::string &path, const std::string &what) noexcept;

} // namespace dlm
