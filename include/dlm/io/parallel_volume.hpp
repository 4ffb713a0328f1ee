// Datasets that every rank writes at once, each its own box of the grid,
// through parallel HDF5 (MPI-IO, independent writes: measured the fastest
// here, perf/RESULTS.md "One output file"). Rank 0 creates the file and its
// datasets first (RunOutput::volume_dataset, write_checkpoint without state)
// and closes it; then every rank calls write_parts. No HDF5 or MPI types
// here. Implemented in src/io/parallel_volume.cpp.
#pragma once

#include <string>
#include <vector>

namespace dlm {

// Built with parallel HDF5 (Debian's libhdf5-openmpi-dev).
bool parallel_hdf5();

// One rank's part of one dataset: the hyperslab (start, stride, count,
// block per dimension, in elements) and its values, contiguous in the
// hyperslab's order, float or double (`bytes` 4 or 8).
struct DatasetPart {
  std::string dataset; // path in the file
  std::vector<unsigned long long> start, stride, count, block;
  const void *values = nullptr;
  int bytes = 4;
};

// Opens `file` on every rank, writes this rank's parts (every rank passes
// the same datasets in the same order) and closes it. Collective. Throws
// std::runtime_error naming the file and dataset.
void write_parts(const std::string &file, const std::vector<DatasetPart> &parts);

// The part of a row-major [nx][ny][n] array (flattened, as a volume
// snapshot's [nx][ny][nz] or the checkpoint's padded state, whose rows hold
// nzh slots) that a box of bx x by rows from (ox, oy) holds: bx blocks of
// by * n contiguous values, ny * n apart.
DatasetPart rows_part(const std::string &dataset, long long ny, long long n, long long ox,
                      long long oy, long long bx, long long by, const void *values, int bytes);

} // namespace dlm
