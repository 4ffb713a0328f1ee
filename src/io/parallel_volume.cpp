// Definitions of io/parallel_volume.hpp.
#include "dlm/io/parallel_volume.hpp"

#include "dlm/io/disk_space.hpp"
#include "dlm/io/hdf5_handle.hpp" // the parallel library's hdf5.h includes mpi.h
#include "dlm/parallel/ranks.hpp"

#include <cerrno>
#include <stdexcept>

namespace dlm {

#ifdef DLM_PARALLEL_HDF5

bool parallel_hdf5() { return true; }

void write_parts(const std::string &file, const std::vector<DatasetPart> &parts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // Every failure here is agreed over the ranks before anything is closed
  // (a collective call), and thrown on every rank alike, naming the first
  // failing rank's file, dataset, bytes and free space.
  auto fail = [&](const std::string &mine) {
    const std::string first = first_message(mine);
    if (!first.empty())
      throw OutputError(first);
  };
  Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (fapl.get() < 0 || H5Pset_fapl_mpio(fapl.get(), MPI_COMM_WORLD, MPI_INFO_NULL) < 0)
    throw std::runtime_error("parallel HDF5: H5Pset_fapl_mpio failed");
  // The file itself is closed below, collectively, after the ranks agree.
  errno = 0;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, fapl.get());
  fapl.reset();
  fail(f < 0 ? write_failure(file, "parallel HDF5 H5Fopen", 0, errno) : std::string());
  Hdf5Handle dxpl(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  H5Pset_dxpl_mpio(dxpl.get(), H5FD_MPIO_INDEPENDENT);
  std::string error;
  for (const DatasetPart &p : parts) {
    std::vector<hsize_t> start(p.start.begin(), p.start.end()),
        stride(p.stride.begin(), p.stride.end()), count(p.count.begin(), p.count.end()),
        block(p.block.begin(), p.block.end());
    hsize_t n = 1;
    for (std::size_t a = 0; a < count.size(); ++a)
      n *= count[a] * block[a];
    bool good = false;
    {
      const Hdf5Handle d(H5Dopen2(f, p.dataset.c_str(), H5P_DEFAULT), H5Dclose);
      if (d.get() < 0) {
        error = "H5Dopen(" + p.dataset + ")";
        break;
      }
      const Hdf5Handle space(H5Dget_space(d.get()), H5Sclose);
      const Hdf5Handle mem(H5Screate_simple(1, &n, nullptr), H5Sclose);
      errno = 0;
      good = H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), stride.data(),
                                 count.data(), block.data()) >= 0 &&
             H5Dwrite(d.get(), p.bytes == 8 ? H5T_NATIVE_DOUBLE : H5T_NATIVE_FLOAT, mem.get(),
                      space.get(), dxpl.get(), p.values) >= 0;
    } // mem, space and d closed, in that order, before errno is read
    if (!good) {
      error = write_failure(file, "parallel HDF5 H5Dwrite(" + p.dataset + ")", double(n) * p.bytes,
                            errno);
      break;
    }
  }
  dxpl.reset();
  // A failure on any rank: the reserve (rank 0's, in the output folder) goes
  // before the collective close, which may need the room for its metadata.
  if (max_over_ranks(error.empty() ? 0 : 1) != 0) {
    release_reserved_space();
    max_over_ranks(0); // released before any rank flushes
  }
  errno = 0;
  if (H5Fclose(f) < 0) {
    note_hdf5_unclosed();
    if (error.empty())
      error = write_failure(file, "parallel HDF5 H5Fclose", 0, errno);
  }
  fail(error);
}

#else

bool parallel_hdf5() { return false; }

void write_parts(const std::string &, const std::vector<DatasetPart> &) {
  throw std::logic_error("write_parts: dlm was built without parallel HDF5");
}

#endif

DatasetPart rows_part(const std::string &dataset, long long ny, long long n, long long ox,
                      long long oy, long long bx, long long by, const void *values, int bytes) {
  DatasetPart p;
  p.dataset = dataset;
  p.start = {(unsigned long long)((ox * ny + oy) * n)};
  p.stride = {(unsigned long long)(ny * n)};
  p.count = {(unsigned long long)bx};
  p.block = {(unsigned long long)(by * n)};
  p.values = values;
  p.bytes = bytes;
  return p;
}

} // namespace dlm
