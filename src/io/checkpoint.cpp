// Checkpoint files (include/dlm/io/checkpoint.hpp), through the HDF5 C API.
#include "dlm/io/checkpoint.hpp"

#include "dlm/core/input_error.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/io/hdf5_handle.hpp"

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace dlm {
namespace {

namespace fs = std::filesystem;

// Throws OutputError (io/hdf5_handle.hpp) on a negative HDF5 return.
template <class T> T ok(T rc, const char *what, const std::string &file, double bytes = 0) {
  if (rc < 0)
    throw_hdf5_write_failure(file, std::string("checkpoint, HDF5 ") + what, bytes, errno);
  return rc;
}

void attr_string(hid_t obj, const char *name, const std::string &v, const std::string &file) {
  const Hdf5Handle t(ok(H5Tcopy(H5T_C_S1), "H5Tcopy", file), H5Tclose);
  H5Tset_size(t.get(), v.empty() ? 1 : v.size());
  const Hdf5Handle sp(ok(H5Screate(H5S_SCALAR), "H5Screate", file), H5Sclose);
  const Hdf5Handle a(
      ok(H5Acreate2(obj, name, t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2", file),
      H5Aclose);
  const std::string data = v.empty() ? std::string(1, '\0') : v;
  ok(H5Awrite(a.get(), t.get(), data.data()), "H5Awrite", file);
}

void attr_num(hid_t obj, const char *name, hid_t type, const void *v, hsize_t n,
              const std::string &file) {
  const Hdf5Handle sp(
      ok(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), "H5Screate", file),
      H5Sclose);
  const Hdf5Handle a(
      ok(H5Acreate2(obj, name, type, sp.get(), H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2", file),
      H5Aclose);
  ok(H5Awrite(a.get(), type, v), "H5Awrite", file);
}

// data == nullptr: allocated now and never filled, for the ranks to write
// (io/parallel_volume.hpp).
void dataset(hid_t loc, const char *name, hid_t type, const std::vector<hsize_t> &dims,
             const void *data, const std::string &file) {
  const Hdf5Handle sp(
      ok(H5Screate_simple(int(dims.size()), dims.data(), nullptr), "H5Screate", file), H5Sclose);
  Hdf5Handle dcpl(ok(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", file), H5Pclose);
  if (!data) {
    ok(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), "H5Pset_alloc_time", file);
    ok(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER), "H5Pset_fill_time", file);
  }
  const Hdf5Handle d(ok(H5Dcreate2(loc, name, type, sp.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                        "H5Dcreate2", file),
                     H5Dclose);
  dcpl.reset();
  hsize_t count = 1;
  for (auto n : dims)
    count *= n;
  errno = 0;
  if (count > 0 && data)
    ok(H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite", file,
       double(count) * double(H5Tget_size(type)));
}

// Reader: any failure is an InputError naming the file.
struct Reader {
  std::string path;
  [[noreturn]] void fail(const std::string &what) const {
    throw InputError("restart: '" + path + "' " + what + "; allowed: a checkpoint written by " +
                     "`dlm run` (checkpoint_every, checkpoint_minutes, SIGINT or SIGTERM)");
  }
  Hdf5Handle attr(hid_t obj, const char *name) const {
    if (H5Aexists(obj, name) <= 0)
      fail(std::string("has no attribute '") + name + "'");
    return Hdf5Handle(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  }
  std::string str(hid_t obj, const char *name) const {
    std::string v;
    herr_t rc = 0;
    {
      const Hdf5Handle a = attr(obj, name);
      const Hdf5Handle t(H5Aget_type(a.get()), H5Tclose);
      const std::size_t n = H5Tget_size(t.get());
      v.assign(n, '\0');
      const Hdf5Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mt.get(), n);
      rc = H5Aread(a.get(), mt.get(), v.data());
    }
    if (rc < 0)
      fail(std::string("attribute '") + name + "' is not a string");
    while (!v.empty() && v.back() == '\0')
      v.pop_back();
    return v;
  }
  template <class T> void num(hid_t obj, const char *name, hid_t type, T *out, hssize_t n) const {
    bool good = false;
    {
      const Hdf5Handle a = attr(obj, name);
      const Hdf5Handle sp(H5Aget_space(a.get()), H5Sclose);
      good = H5Sget_simple_extent_npoints(sp.get()) == n && H5Aread(a.get(), type, out) >= 0;
    }
    if (!good)
      fail(std::string("attribute '") + name + "' is not " + std::to_string(n) + " number(s)");
  }
  // Reads a dataset as `type` into bytes; `count` receives the element count.
  std::vector<unsigned char> data(hid_t loc, const std::string &name, hid_t type,
                                  std::vector<hsize_t> *dims = nullptr) const {
    if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0)
      fail("has no dataset '" + name + "'");
    std::vector<hsize_t> n;
    std::vector<unsigned char> v;
    herr_t rc = 0;
    {
      const Hdf5Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
      const Hdf5Handle sp(H5Dget_space(d.get()), H5Sclose);
      n.resize(std::max(0, H5Sget_simple_extent_ndims(sp.get())));
      H5Sget_simple_extent_dims(sp.get(), n.data(), nullptr);
      const hssize_t count = H5Sget_simple_extent_npoints(sp.get());
      v.resize(std::size_t(std::max<hssize_t>(count, 0)) * H5Tget_size(type));
      rc = v.empty() ? 0 : H5Dread(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    }
    if (rc < 0)
      fail("dataset '" + name + "' cannot be read");
    if (dims)
      *dims = n;
    return v;
  }
  template <class T> std::vector<T> values(hid_t loc, const std::string &name, hid_t type) const {
    const auto b = data(loc, name, type);
    std::vector<T> v(b.size() / sizeof(T));
    std::copy(b.begin(), b.end(), reinterpret_cast<unsigned char *>(v.data()));
    return v;
  }
};

} // namespace

void write_checkpoint(const std::string &path, const Checkpoint &c) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string partial = path + ".partial";
  // CLOSE_STRONG: closing the file also closes what an error left open.
  // The file itself: close_hdf5_file below, which reports a failed close.
  Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  errno = 0;
  const hid_t f = H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  fapl.reset();
  if (f < 0)
    throw OutputError(write_failure(partial, "creating the checkpoint", 0, errno));
  try {
    const hid_t scalar = c.scalar_bytes == 4 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
    const long long step = c.step;
    attr_num(f, "step", H5T_NATIVE_LLONG, &step, 1, partial);
    attr_num(f, "scalar_bytes", H5T_NATIVE_INT, &c.scalar_bytes, 1, partial);
    attr_num(f, "dims", H5T_NATIVE_LLONG, c.dims.data(), 3, partial);
    attr_num(f, "padded_size", H5T_NATIVE_LLONG, &c.padded_size, 1, partial);
    attr_num(f, "snap_index", H5T_NATIVE_INT, &c.snap_index, 1, partial);
    attr_num(f, "blowup_reference", H5T_NATIVE_DOUBLE, &c.blowup_reference, 1, partial);
    attr_string(f, "scene_key", c.scene_key, partial);
    attr_string(f, "scene", c.scene, partial);
    {
      const Hdf5Handle gs(
          ok(H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2", partial),
          H5Gclose);
      for (int q = 0; q < 6; ++q) {
        if (!c.state[q].empty() && c.state[q].size() != std::size_t(c.padded_size) * c.scalar_bytes)
          throw std::logic_error("write_checkpoint: state array of the wrong size");
        dataset(gs.get(), kCheckpointFields[q], scalar, {hsize_t(c.padded_size)},
                c.state[q].empty() ? nullptr : c.state[q].data(), partial);
      }
    }
    if (c.rec_rows > 0 && c.rec_cols > 0)
      dataset(f, "receivers", scalar, {hsize_t(c.rec_rows), hsize_t(c.rec_cols)}, c.recorded.data(),
              partial);
    if (!c.absorber.empty())
      dataset(f, "absorber", scalar, {hsize_t(c.absorber.size() / c.scalar_bytes)},
              c.absorber.data(), partial);
    const Hdf5Handle gn(ok(H5Gcreate2(f, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           "H5Gcreate2", partial),
                        H5Gclose);
    for (std::size_t q = 0; q < c.snapshots.size(); ++q) {
      const SnapshotRecord &s = c.snapshots[q];
      const std::string name = std::to_string(q);
      const Hdf5Handle g(
          ok(H5Gcreate2(gn.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             "H5Gcreate2", partial),
          H5Gclose);
      const int vol = s.volume ? 1 : 0;
      attr_num(g.get(), "volume", H5T_NATIVE_INT, &vol, 1, partial);
      attr_string(g.get(), "plane", s.plane, partial);
      attr_num(g.get(), "through", H5T_NATIVE_DOUBLE, &s.through, 1, partial);
      attr_string(g.get(), "field", s.field, partial);
      attr_num(g.get(), "index", H5T_NATIVE_INT, &s.index, 1, partial);
      attr_num(g.get(), "time", H5T_NATIVE_DOUBLE, &s.time, 1, partial);
      for (auto [cn, cv] :
           {std::pair{"coord_a", &s.coord_a}, {"coord_b", &s.coord_b}, {"coord_c", &s.coord_c}})
        dataset(g.get(), cn, H5T_NATIVE_DOUBLE, {hsize_t(cv->size())}, cv->data(), partial);
      const std::size_t n =
          s.volume ? s.coord_a.size() * s.coord_b.size() * s.coord_c.size() : s.values.size();
      if (!s.values.empty() && s.values.size() != n)
        throw std::logic_error("write_checkpoint: snapshot values of the wrong size");
      dataset(g.get(), "values", H5T_NATIVE_DOUBLE, {hsize_t(n)},
              s.values.empty() && n > 0 ? nullptr : s.values.data(), partial);
    }
  } catch (...) {
    close_hdf5_file(f, partial, "closing the checkpoint");
    throw;
  }
  const std::string error = close_hdf5_file(f, partial, "closing the checkpoint");
  if (!error.empty())
    throw OutputError(error);
  bool deferred = false;
  for (const auto &a : c.state)
    deferred = deferred || a.empty();
  for (const auto &r : c.snapshots)
    deferred = deferred || (r.volume && r.values.empty());
  if (!deferred)
    commit_checkpoint(path);
}

void commit_checkpoint(const std::string &path) {
  const std::string partial = path + ".partial";
  std::error_code ec;
  fs::rename(partial, path, ec);
  if (ec)
    throw OutputError("checkpoint: cannot rename '" + partial + "' to '" + path +
                      "': " + ec.message());
}

Checkpoint read_checkpoint(const std::string &path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Reader r{path};
  if (!fs::is_regular_file(path))
    r.fail("does not exist");
  const Hdf5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const hid_t f = file.get();
  if (f < 0)
    r.fail("is not an HDF5 file");
  Checkpoint c;
  long long step = 0;
  r.num(f, "step", H5T_NATIVE_LLONG, &step, 1);
  c.step = long(step);
  r.num(f, "scalar_bytes", H5T_NATIVE_INT, &c.scalar_bytes, 1);
  if (c.scalar_bytes != 4 && c.scalar_bytes != 8)
    r.fail("has scalar_bytes = " + std::to_string(c.scalar_bytes));
  r.num(f, "dims", H5T_NATIVE_LLONG, c.dims.data(), 3);
  r.num(f, "padded_size", H5T_NATIVE_LLONG, &c.padded_size, 1);
  r.num(f, "snap_index", H5T_NATIVE_INT, &c.snap_index, 1);
  r.num(f, "blowup_reference", H5T_NATIVE_DOUBLE, &c.blowup_reference, 1);
  c.scene_key = r.str(f, "scene_key");
  c.scene = r.str(f, "scene");
  const hid_t scalar = c.scalar_bytes == 4 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
  for (int q = 0; q < 6; ++q) {
    c.state[q] = r.data(f, std::string("state/") + kCheckpointFields[q], scalar);
    if (c.state[q].size() != std::size_t(c.padded_size) * c.scalar_bytes)
      r.fail(std::string("dataset 'state/") + kCheckpointFields[q] + "' has the wrong size");
  }
  if (H5Lexists(f, "receivers", H5P_DEFAULT) > 0) {
    std::vector<hsize_t> d;
    c.recorded = r.data(f, "receivers", scalar, &d);
    if (d.size() != 2)
      r.fail("dataset 'receivers' is not 2-D");
    c.rec_rows = (long long)d[0];
    c.rec_cols = (long long)d[1];
  }
  if (H5Lexists(f, "absorber", H5P_DEFAULT) > 0)
    c.absorber = r.data(f, "absorber", scalar);
  for (int q = 0;; ++q) {
    const std::string g = "snapshots/" + std::to_string(q);
    if (H5Lexists(f, "snapshots", H5P_DEFAULT) <= 0 || H5Lexists(f, g.c_str(), H5P_DEFAULT) <= 0)
      break;
    const Hdf5Handle group(H5Gopen2(f, g.c_str(), H5P_DEFAULT), H5Gclose);
    const hid_t gid = group.get();
    SnapshotRecord s;
    int vol = 0;
    r.num(gid, "volume", H5T_NATIVE_INT, &vol, 1);
    s.volume = vol != 0;
    s.plane = r.str(gid, "plane");
    r.num(gid, "through", H5T_NATIVE_DOUBLE, &s.through, 1);
    s.field = r.str(gid, "field");
    r.num(gid, "index", H5T_NATIVE_INT, &s.index, 1);
    r.num(gid, "time", H5T_NATIVE_DOUBLE, &s.time, 1);
    s.coord_a = r.values<double>(gid, "coord_a", H5T_NATIVE_DOUBLE);
    s.coord_b = r.values<double>(gid, "coord_b", H5T_NATIVE_DOUBLE);
    s.coord_c = r.values<double>(gid, "coord_c", H5T_NATIVE_DOUBLE);
    s.values = r.values<double>(gid, "values", H5T_NATIVE_DOUBLE);
    c.snapshots.push_back(std::move(s));
  }
  return c;
}

} // namespace dlm
