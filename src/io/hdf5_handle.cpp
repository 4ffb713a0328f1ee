// Definitions of io/hdf5_handle.hpp.
#include "dlm/io/hdf5_handle.hpp"

#include "dlm/io/disk_space.hpp"

#include <cerrno>

namespace dlm {

void throw_hdf5_write_failure(const std::string &file, const std::string &what, double bytes,
                              int err) {
  const std::string message = write_failure(file, what, bytes, err);
  release_reserved_space();
  throw OutputError(message);
}

std::string close_hdf5_file(hid_t f, const std::string &path, const std::string &what) noexcept {
  std::string error;
  errno = 0;
  if (H5Fflush(f, H5F_SCOPE_LOCAL) < 0) {
    try {
      error = write_failure(path, what, 0, errno);
    } catch (...) {
      error = "output: writing '" + path + "' failed";
    }
    // Measured on a full 2 MiB tmpfs (HDF5 1.10.8): after the reserve is
    // gone the close succeeds, even where this second flush still fails.
    release_reserved_space();
    H5Fflush(f, H5F_SCOPE_LOCAL);
  }
  if (H5Fclose(f) < 0) {
    note_hdf5_unclosed();
    if (error.empty())
      error = "output: closing '" + path + "' failed (" + what + ")";
  }
  return error;
}

} // namespace dlm
