// Gathered against collective (parallel HDF5) writes of a volume snapshot,
// the measurement behind the choice `mpirun -np N dlm run` makes for its one
// output file (perf/RESULTS.md, "Scale out: one output file").
//
// Every rank holds its x-y pencil of an N^3 float field (whole z columns, as
// in src/parallel/decomposition.cpp's plan), and the field is written three
// times (ux, uy, uz) into one new HDF5 file as an [N, N, N] dataset:
//   gathered:    MPI_Gatherv of the pencils to rank 0, which puts them in
//                grid order and writes with the default (sec2) driver, as
//                dlm does today;
//   collective:  the MPI-IO driver, every rank writing its hyperslab with
//                H5FD_MPIO_COLLECTIVE;
//   independent: the same with H5FD_MPIO_INDEPENDENT.
// Each pass is timed from a barrier to the last rank's H5Fclose; the file is
// checked on rank 0 against the values every rank wrote (a value of its
// grid point) before the times are trusted.
//
// Built by perf/run_snapshot_io.sh against Debian's parallel HDF5
// (libhdf5-openmpi-dev); dlm itself does not link it.
#include <hdf5.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

struct Pencil {
  int x0, nx, y0, ny;
};

// Point pairs shared out as evenly as they go, the first parts taking one
// pair more (the rule of dlm's box_of).
void share(int points, int parts, int part, int &origin, int &count) {
  const int pairs = points / 2, base = pairs / parts, extra = pairs % parts;
  origin = 2 * (part * base + std::min(part, extra));
  count = 2 * (base + (part < extra ? 1 : 0));
}

float value_at(long i, long j, long k, int field) {
  return float(((i * 7 + j) * 13 + k) % 1000 + field * 1000);
}

void die(const char *what) {
  std::fprintf(stderr, "snapshot_io: %s failed\n", what);
  MPI_Abort(MPI_COMM_WORLD, 1);
}
hid_t ok(hid_t h, const char *what) {
  if (h < 0)
    die(what);
  return h;
}

// The [n][n][n] float dataset of field f (ux, uy, uz).
hid_t field_dataset(hid_t file, int n, int f) {
  const hsize_t dims[3] = {hsize_t(n), hsize_t(n), hsize_t(n)};
  const hid_t space = ok(H5Screate_simple(3, dims, nullptr), "H5Screate_simple");
  const std::string name = "u" + std::string(1, char('x' + f));
  const hid_t d = ok(H5Dcreate2(file, name.c_str(), H5T_NATIVE_FLOAT, space, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT),
                     "H5Dcreate2");
  H5Sclose(space);
  return d;
}

double write_gathered(const std::string &path, int n, const Pencil &me,
                      const std::vector<Pencil> &all, const std::vector<std::vector<float>> &fields,
                      int rank, int size) {
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  std::vector<int> counts(size), displs(size);
  for (int r = 0; r < size; ++r) {
    counts[r] = all[r].nx * all[r].ny * n;
    displs[r] = r == 0 ? 0 : displs[r - 1] + counts[r - 1];
  }
  const std::size_t total = std::size_t(n) * n * n;
  std::vector<float> parts(rank == 0 ? total : 0), grid(rank == 0 ? total : 0);
  hid_t file = -1;
  if (rank == 0)
    file = ok(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "H5Fcreate");
  for (std::size_t f = 0; f < fields.size(); ++f) {
    MPI_Gatherv(fields[f].data(), me.nx * me.ny * n, MPI_FLOAT, parts.data(), counts.data(),
                displs.data(), MPI_FLOAT, 0, MPI_COMM_WORLD);
    if (rank != 0)
      continue;
    for (int r = 0; r < size; ++r)
      for (int i = 0; i < all[r].nx; ++i)
        for (int j = 0; j < all[r].ny; ++j)
          std::copy_n(&parts[displs[r] + (std::size_t(i) * all[r].ny + j) * n], n,
                      &grid[((std::size_t(all[r].x0) + i) * n + all[r].y0 + j) * n]);
    const hid_t d = field_dataset(file, n, int(f));
    if (H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, grid.data()) < 0)
      die("H5Dwrite");
    H5Dclose(d);
  }
  if (rank == 0)
    H5Fclose(file);
  MPI_Barrier(MPI_COMM_WORLD);
  return MPI_Wtime() - t0;
}

double write_parallel(const std::string &path, int n, const Pencil &me,
                      const std::vector<std::vector<float>> &fields, bool collective) {
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  hid_t fapl = ok(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate");
  H5Pset_fapl_mpio(fapl, MPI_COMM_WORLD, MPI_INFO_NULL);
  hid_t file = ok(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "H5Fcreate(mpio)");
  H5Pclose(fapl);
  hid_t dxpl = ok(H5Pcreate(H5P_DATASET_XFER), "H5Pcreate");
  H5Pset_dxpl_mpio(dxpl, collective ? H5FD_MPIO_COLLECTIVE : H5FD_MPIO_INDEPENDENT);
  for (std::size_t f = 0; f < fields.size(); ++f) {
    const hid_t d = field_dataset(file, n, int(f));
    const hid_t space = ok(H5Dget_space(d), "H5Dget_space");
    const hsize_t start[3] = {hsize_t(me.x0), hsize_t(me.y0), 0};
    const hsize_t count[3] = {hsize_t(me.nx), hsize_t(me.ny), hsize_t(n)};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t mem = ok(H5Screate_simple(3, count, nullptr), "H5Screate_simple");
    if (H5Dwrite(d, H5T_NATIVE_FLOAT, mem, space, dxpl, fields[f].data()) < 0)
      die("H5Dwrite(mpio)");
    H5Sclose(mem);
    H5Dclose(d);
    H5Sclose(space);
  }
  H5Pclose(dxpl);
  H5Fclose(file);
  MPI_Barrier(MPI_COMM_WORLD);
  return MPI_Wtime() - t0;
}

// Rank 0 reads the file back; every value must be the one its grid point was given.
bool check_file(const std::string &path, int n, int nfields) {
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0)
    return false;
  std::vector<float> v(std::size_t(n) * n * n);
  bool good = true;
  for (int f = 0; f < nfields && good; ++f) {
    const std::string name = "u" + std::string(1, char('x' + f));
    hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    good = d >= 0 && H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0;
    for (long i = 0; i < n && good; ++i)
      for (long j = 0; j < n && good; ++j)
        for (long k = 0; k < n && good; ++k)
          good = v[(i * n + j) * n + k] == value_at(i, j, k, f);
    if (d >= 0)
      H5Dclose(d);
  }
  H5Fclose(file);
  return good;
}

} // namespace

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 4) {
    if (rank == 0)
      std::fprintf(stderr, "usage: snapshot_io N REPEATS FOLDER (N even)\n");
    MPI_Finalize();
    return 2;
  }
  const int n = std::atoi(argv[1]), repeats = std::atoi(argv[2]);
  const std::string folder = argv[3];
  // The pencil grid dlm's plan takes for a cube: as square as the ranks go.
  int dims[2] = {0, 0};
  MPI_Dims_create(size, 2, dims);
  std::vector<Pencil> all(size);
  for (int r = 0; r < size; ++r) {
    share(n, dims[0], r / dims[1], all[r].x0, all[r].nx);
    share(n, dims[1], r % dims[1], all[r].y0, all[r].ny);
  }
  const Pencil me = all[rank];
  std::vector<std::vector<float>> fields(3, std::vector<float>(std::size_t(me.nx) * me.ny * n));
  for (int f = 0; f < 3; ++f)
    for (int i = 0; i < me.nx; ++i)
      for (int j = 0; j < me.ny; ++j)
        for (int k = 0; k < n; ++k)
          fields[f][(std::size_t(i) * me.ny + j) * n + k] = value_at(me.x0 + i, me.y0 + j, k, f);
  const double mb = 3.0 * n * n * n * sizeof(float) / 1e6;
  const char *names[3] = {"gathered", "collective", "independent"};
  for (int rep = 0; rep < repeats; ++rep)
    for (int m = 0; m < 3; ++m) {
      const std::string path = folder + "/snap-" + names[m] + "-" + std::to_string(size) + ".h5";
      const double t = m == 0 ? write_gathered(path, n, me, all, fields, rank, size)
                              : write_parallel(path, n, me, fields, m == 1);
      if (rank == 0) {
        const bool good = check_file(path, n, 3);
        std::printf("%s,%d,%d,%dx%d,%d,%.1f,%.4f,%.0f,%s\n", names[m], n, size, dims[0], dims[1],
                    rep, mb, t, mb / t, good ? "ok" : "WRONG");
        std::fflush(stdout);
        std::remove(path.c_str());
      }
      MPI_Barrier(MPI_COMM_WORLD);
    }
  MPI_Finalize();
  return 0;
}
