// Definitions of io/parallel_volume.hpp.
#include "dlm/io/parallel_volume.hpp"

#include <hdf5.h> // the parallel library includes mpi.h

#include <stdexcept>

namespace dlm {

#ifdef DLM_PARALLEL_HDF5

bool parallel_hdf5() { return true; }

void write_parts(const std::string &file, const std::vector<DatasetPart> &parts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  auto fail = [&](const std::string &what) {
    throw std::runtime_error("parallel HDF5: " + what + " failed on '" + file + "'");
  };
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0 || H5Pset_fapl_mpio(fapl, MPI_COMM_WORLD, MPI_INFO_NULL) < 0)
    fail("H5Pset_fapl_mpio");
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  if (f < 0)
    fail("H5Fopen");
  const hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
  H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_INDEPENDENT);
  std::string error;
  for (const DatasetPart &p : parts) {
    const hid_t d = H5Dopen2(f, p.dataset.c_str(), H5P_DEFAULT);
    if (d < 0) {
      error = "H5Dopen(" + p.dataset + ")";
      break;
    }
    const hid_t space = H5Dget_space(d);
    std::vector<hsize_t> start(p.start.begin(), p.start.end()),
        stride(p.stride.begin(), p.stride.end()), count(p.count.begin(), p.count.end()),
        block(p.block.begin(), p.block.end());
    hsize_t n = 1;
    for (std::size_t a = 0; a < count.size(); ++a)
      n *= count[a] * block[a];
    const hid_t mem = H5Screate_simple(1, &n, nullptr);
    const bool good = H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), stride.data(),
                                          count.data(), block.data()) >= 0 &&
                      H5Dwrite(d, p.bytes == 8 ? H5T_NATIVE_DOUBLE : H5T_NATIVE_FLOAT, mem, space,
                               dxpl, p.values) >= 0;
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(d);
    if (!good) {
      error = "H5Dwrite(" + p.dataset + ")";
      break;
    }
  }
  H5Pclose(dxpl);
  if (H5Fclose(f) < 0 && error.empty())
    error = "H5Fclose";
  if (!error.empty())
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
