// HDF5 + XDMF output of a run. See include/dlm/io/output.hpp for the schema.
#include "dlm/io/output.hpp"

#include "dlm/core/input_error.hpp"
#include "dlm/io/disk_space.hpp"
#include "dlm/io/hdf5_handle.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <locale>
#include <map>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unistd.h>

#ifndef DLM_VERSION
#define DLM_VERSION "unknown"
#endif

namespace fs = std::filesystem;

namespace dlm {
namespace {

// A failed HDF5 call: an OutputError naming the file, what was written (and
// its bytes, where known) and the free space (io/hdf5_handle.hpp).
[[noreturn]] void hdf5_fail(const std::string &what, const std::string &file, double bytes = 0) {
  throw_hdf5_write_failure(file, "HDF5 " + what, bytes, errno);
}

hid_t check(hid_t id, const std::string &what, const std::string &file, double bytes = 0) {
  if (id < 0)
    hdf5_fail(what, file, bytes);
  return id;
}

// Variable-length UTF-8 strings: h5py reads them back as str.
Hdf5Handle vlen_string_type(const std::string &file) {
  Hdf5Handle t(check(H5Tcopy(H5T_C_S1), "H5Tcopy", file), H5Tclose);
  check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size", file);
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset", file);
  return t;
}

// Replaces an attribute if it exists, so attribute() can be called twice.
Hdf5Handle fresh_attribute(hid_t obj, const std::string &name, hid_t type, hid_t space,
                           const std::string &file) {
  htri_t exists = H5Aexists(obj, name.c_str());
  check(exists, "H5Aexists(" + name + ")", file);
  if (exists > 0)
    check(H5Adelete(obj, name.c_str()), "H5Adelete(" + name + ")", file);
  return Hdf5Handle(check(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                          "H5Acreate(" + name + ")", file),
                    H5Aclose);
}

void write_attr(hid_t obj, const std::string &name, const std::string &value,
                const std::string &file) {
  Hdf5Handle type = vlen_string_type(file);
  Hdf5Handle space(check(H5Screate(H5S_SCALAR), "H5Screate", file), H5Sclose);
  Hdf5Handle a = fresh_attribute(obj, name, type.get(), space.get(), file);
  const char *p = value.c_str();
  check(H5Awrite(a.get(), type.get(), &p), "H5Awrite(" + name + ")", file);
}

void write_attr(hid_t obj, const std::string &name, double value, const std::string &file) {
  Hdf5Handle space(check(H5Screate(H5S_SCALAR), "H5Screate", file), H5Sclose);
  Hdf5Handle a = fresh_attribute(obj, name, H5T_IEEE_F64LE, space.get(), file);
  check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value), "H5Awrite(" + name + ")", file);
}

void write_attr(hid_t obj, const std::string &name, int value, const std::string &file) {
  Hdf5Handle space(check(H5Screate(H5S_SCALAR), "H5Screate", file), H5Sclose);
  Hdf5Handle a = fresh_attribute(obj, name, H5T_STD_I32LE, space.get(), file);
  check(H5Awrite(a.get(), H5T_NATIVE_INT, &value), "H5Awrite(" + name + ")", file);
}

// Opens /a/b/c, creating the missing groups on the way.
Hdf5Handle ensure_group(hid_t file_id, const std::string &path, const std::string &file) {
  Hdf5Handle g(check(H5Gopen2(file_id, "/", H5P_DEFAULT), "H5Gopen(/)", file), H5Gclose);
  std::string sofar;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '/')) {
    if (part.empty())
      continue;
    sofar += "/" + part;
    htri_t exists = H5Lexists(g.get(), part.c_str(), H5P_DEFAULT);
    check(exists, "H5Lexists(" + sofar + ")", file);
    hid_t next = exists > 0
                     ? H5Gopen2(g.get(), part.c_str(), H5P_DEFAULT)
                     : H5Gcreate2(g.get(), part.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    g = Hdf5Handle(check(next, "opening group " + sofar, file), H5Gclose);
  }
  return g;
}

template <class T>
Hdf5Handle write_dataset(hid_t loc, const std::string &name, hid_t file_type, hid_t mem_type,
                         const std::vector<hsize_t> &dims, const T *data, const std::string &file) {
  Hdf5Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                         "H5Screate_simple", file),
                   H5Sclose);
  Hdf5Handle d(check(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                                H5P_DEFAULT),
                     "H5Dcreate(" + name + ")", file),
               H5Dclose);
  // A zero-sized dataset has nothing to write (and data may be null).
  hsize_t n = 1;
  for (hsize_t v : dims)
    n *= v;
  errno = 0;
  if (n > 0)
    check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          "H5Dwrite(" + name + ")", file, double(n) * double(H5Tget_size(file_type)));
  return d;
}

// A dataset whose space is allocated now and never filled, for the ranks to
// write their parts into (io/parallel_volume.hpp) once the file is closed.
Hdf5Handle create_unwritten(hid_t loc, const std::string &name, hid_t file_type,
                            const std::vector<hsize_t> &dims, const std::string &file) {
  Hdf5Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                         "H5Screate_simple", file),
                   H5Sclose);
  Hdf5Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", file), H5Pclose);
  check(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), "H5Pset_alloc_time", file);
  check(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER), "H5Pset_fill_time", file);
  return Hdf5Handle(check(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                     dcpl.get(), H5P_DEFAULT),
                          "H5Dcreate(" + name + ")", file),
                    H5Dclose);
}

void require_size(std::size_t got, std::size_t want, const std::string &what) {
  if (got != want)
    throw std::invalid_argument("RunOutput: " + what + " has " + std::to_string(got) +
                                " values, expected " + std::to_string(want));
}

std::string field_units(const std::string &field) {
  if (field.size() == 2 && (field[1] == 'x' || field[1] == 'y' || field[1] == 'z')) {
    if (field[0] == 'u')
      return "m";
    if (field[0] == 'v')
      return "m/s";
  }
  throw std::invalid_argument("RunOutput: snapshot field '" + field +
                              "' unknown; allowed: ux, uy, uz, vx, vy, vz");
}

std::string index_name(int index) {
  if (index < 0)
    throw std::invalid_argument("RunOutput: snapshot index must be >= 0, got " +
                                std::to_string(index));
  // Zero-padded so that h5py and h5ls list the snapshots in time order.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf;
}

// Shortest text that reads back as the same double (0.16, not 0.16000000000000001).
std::string fmt_double(double v) {
  for (int p = 15;; ++p) {
    std::ostringstream o;
    o.imbue(std::locale::classic()); // XML wants '.', whatever the global locale
    o << std::setprecision(p) << v;
    if (p >= 17 || std::strtod(o.str().c_str(), nullptr) == v)
      return o.str();
  }
}

// The stored type follows the values' type, so a double run keeps its digits.
template <class T> struct Stored;
template <> struct Stored<float> {
  static hid_t file() { return H5T_IEEE_F32LE; }
  static hid_t mem() { return H5T_NATIVE_FLOAT; }
};
template <> struct Stored<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
};

} // namespace

// One plane (or the volume): its grid and, per snapshot index, the time and
// the fields written. Kept in memory only to write the XDMF at finish().
struct SnapshotGroup {
  bool volume = false;
  double through = 0.0;
  std::vector<std::vector<double>> coords; // plane: a, b; volume: x, y, z
  struct Field {
    std::string name;
    int bytes = 4; // stored precision, for the XDMF
  };
  struct Step {
    double time = 0.0;
    std::vector<Field> fields;
  };
  std::map<int, Step> steps;
};

struct RunOutput::Impl {
  std::string folder, prefix, partial, final_path, xdmf_path;
  hid_t file = -1;
  bool finished = false;
  bool have_receivers = false;
  std::map<std::string, SnapshotGroup> groups;
  SpaceReserve reserve; // released before a close that may find the disk full

  // After an error, or at the end: never leaves HDF5 a file it failed to
  // close (close_hdf5_file).
  void close_file() noexcept {
    if (file >= 0)
      close_hdf5_file(file, partial, "HDF5 H5Fclose");
    file = -1;
  }

  // Shared by both snapshot kinds: one coordinate set per group, checked on
  // every later call because the XDMF describes one grid per group.
  SnapshotGroup &group_for(const std::string &name, bool volume, double through,
                           std::vector<std::vector<double>> coords) {
    auto it = groups.find(name);
    if (it == groups.end()) {
      Hdf5Handle g = ensure_group(file, "/snapshots/" + name, partial);
      static const char *plane_names[] = {"coord_a", "coord_b"};
      static const char *vol_names[] = {"coord_x", "coord_y", "coord_z"};
      for (std::size_t i = 0; i < coords.size(); ++i) {
        Hdf5Handle d = write_dataset(
            g.get(), volume ? vol_names[i] : plane_names[i], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
            {static_cast<hsize_t>(coords[i].size())}, coords[i].data(), partial);
        write_attr(d.get(), "units", std::string("m"), partial);
      }
      SnapshotGroup sg;
      sg.volume = volume;
      sg.through = through;
      sg.coords = std::move(coords);
      return groups.emplace(name, std::move(sg)).first->second;
    }
    SnapshotGroup &sg = it->second;
    if (sg.coords != coords || sg.through != through)
      throw std::invalid_argument("RunOutput: snapshots of '" + name +
                                  "' must all use the same coordinates and through value");
    return sg;
  }

  // values == nullptr: the dataset is created for the ranks to write.
  template <class T>
  void write_snapshot(const std::string &gname, SnapshotGroup &sg, const std::string &field,
                      int index, double time, const std::vector<hsize_t> &dims, const T *values) {
    std::string units = field_units(field);
    std::string iname = index_name(index);
    auto st = sg.steps.find(index);
    if (st != sg.steps.end() && st->second.time != time)
      throw std::invalid_argument("RunOutput: snapshot " + std::to_string(index) + " of '" + gname +
                                  "' written with two different times");
    Hdf5Handle g = ensure_group(file, "/snapshots/" + gname + "/" + field, partial);
    Hdf5Handle d = values ? write_dataset(g.get(), iname, Stored<T>::file(), Stored<T>::mem(), dims,
                                          values, partial)
                          : create_unwritten(g.get(), iname, Stored<T>::file(), dims, partial);
    write_attr(d.get(), "time", time, partial);
    write_attr(d.get(), "units", units, partial);
    write_attr(d.get(), "plane", gname, partial);
    if (!sg.volume)
      write_attr(d.get(), "through", sg.through, partial);
    SnapshotGroup::Step &step = sg.steps[index];
    step.time = time;
    step.fields.push_back({field, int(sizeof(T))});
  }

  template <class T>
  void snapshot_plane(const std::string &plane, double through, const std::string &field, int index,
                      double time, const std::vector<double> &coord_a,
                      const std::vector<double> &coord_b, const std::vector<T> &values);
  template <class T>
  void snapshot_volume(const std::string &field, int index, double time,
                       const std::vector<double> &x, const std::vector<double> &y,
                       const std::vector<double> &z, const std::vector<T> &values);
  template <class T>
  void receivers(const std::vector<std::string> &names, const std::vector<double> &positions,
                 const std::vector<double> &time, const std::vector<T> &displacement,
                 const std::vector<T> &velocity);

  void write_xdmf() const;
};

RunOutput::RunOutput(const std::string &folder, const std::string &prefix) : impl_(new Impl) {
  // unique_ptr-like cleanup if the constructor throws (the destructor won't
  // run).
  struct Guard {
    Impl *p;
    ~Guard() {
      if (p) {
        p->close_file();
        delete p;
      }
    }
  } guard{impl_};

  Impl &m = *impl_;
  m.folder = folder;
  m.prefix = prefix;
  if (folder.empty())
    throw InputError("output.folder: '' is empty; allowed: a writable folder");
  if (prefix.empty() || prefix.find('/') != std::string::npos)
    throw InputError("output.prefix: '" + prefix +
                     "' is not a file name; allowed: a non-empty name without '/'");

  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec)
    throw InputError("output.folder: '" + folder + "' cannot be created (" + ec.message() +
                     "); allowed: a writable folder");
  if (!fs::is_directory(folder, ec))
    throw InputError("output.folder: '" + folder + "' is not a folder; allowed: a writable folder");
  // Permissions alone do not tell (root, read-only mounts): try a real file.
  fs::path probe = fs::path(folder) / (".dlm-write-test-" + std::to_string(::getpid()));
  int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0)
    throw InputError("output.folder: '" + folder + "' is not writable (" + std::strerror(errno) +
                     "); allowed: a writable folder");
  ::close(fd);
  fs::remove(probe, ec);

  fs::path base = fs::path(folder) / prefix;
  m.final_path = base.string() + ".h5";
  m.partial = m.final_path + ".partial";
  m.xdmf_path = base.string() + ".xdmf";
  // Room for HDF5's last flush should the disk fill up (io/disk_space.hpp).
  m.reserve.hold(m.final_path + ".reserve", kSpaceReserveBytes);

  // We report errors ourselves, as exceptions; HDF5's stack dumps are noise.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // CLOSE_STRONG: closing the file also closes anything left open, so a
  // destructor after an exception still releases the file.
  Hdf5Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate", m.partial), H5Pclose);
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "H5Pset_fclose_degree", m.partial);
  m.file = check(H5Fcreate(m.partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), "H5Fcreate",
                 m.partial);
  write_attr(m.file, "complete", 0, m.partial);
  write_attr(m.file, "dlm_version", std::string(DLM_VERSION), m.partial);
  guard.p = nullptr;
}

RunOutput::~RunOutput() {
  // Never rename here: an unfinished run stays .partial with complete = 0.
  impl_->close_file();
  delete impl_;
}

const std::string &RunOutput::partial_path() const { return impl_->partial; }

void RunOutput::attribute(const std::string &name, const std::string &value) {
  if (impl_->file < 0)
    throw std::logic_error("RunOutput::attribute after finish()");
  write_attr(impl_->file, name, value, impl_->partial);
}

void RunOutput::attribute(const std::string &name, double value) {
  if (impl_->file < 0)
    throw std::logic_error("RunOutput::attribute after finish()");
  write_attr(impl_->file, name, value, impl_->partial);
}

void RunOutput::snapshot_plane(const std::string &plane, double through, const std::string &field,
                               int index, double time, const std::vector<double> &coord_a,
                               const std::vector<double> &coord_b,
                               const std::vector<float> &values) {
  impl_->snapshot_plane(plane, through, field, index, time, coord_a, coord_b, values);
}

void RunOutput::snapshot_plane(const std::string &plane, double through, const std::string &field,
                               int index, double time, const std::vector<double> &coord_a,
                               const std::vector<double> &coord_b,
                               const std::vector<double> &values) {
  impl_->snapshot_plane(plane, through, field, index, time, coord_a, coord_b, values);
}

template <class T>
void RunOutput::Impl::snapshot_plane(const std::string &plane, double through,
                                     const std::string &field, int index, double time,
                                     const std::vector<double> &coord_a,
                                     const std::vector<double> &coord_b,
                                     const std::vector<T> &values) {
  if (file < 0)
    throw std::logic_error("RunOutput::snapshot_plane after finish()");
  if (plane != "xy" && plane != "xz" && plane != "yz")
    throw std::invalid_argument("RunOutput: plane '" + plane + "' unknown; allowed: xy, xz, yz");
  require_size(values.size(), coord_a.size() * coord_b.size(), "snapshot " + plane);
  field_units(field); // validate before anything is written
  index_name(index);
  SnapshotGroup &sg = group_for(plane, false, through, {coord_a, coord_b});
  write_snapshot(plane, sg, field, index, time, {coord_a.size(), coord_b.size()}, values.data());
}

void RunOutput::snapshot_volume(const std::string &field, int index, double time,
                                const std::vector<double> &x, const std::vector<double> &y,
                                const std::vector<double> &z, const std::vector<float> &values) {
  impl_->snapshot_volume(field, index, time, x, y, z, values);
}

void RunOutput::snapshot_volume(const std::string &field, int index, double time,
                                const std::vector<double> &x, const std::vector<double> &y,
                                const std::vector<double> &z, const std::vector<double> &values) {
  impl_->snapshot_volume(field, index, time, x, y, z, values);
}

template <class T>
void RunOutput::Impl::snapshot_volume(const std::string &field, int index, double time,
                                      const std::vector<double> &x, const std::vector<double> &y,
                                      const std::vector<double> &z, const std::vector<T> &values) {
  if (file < 0)
    throw std::logic_error("RunOutput::snapshot_volume after finish()");
  require_size(values.size(), x.size() * y.size() * z.size(), "volume snapshot");
  field_units(field);
  index_name(index);
  SnapshotGroup &sg = group_for("volume", true, 0.0, {x, y, z});
  write_snapshot("volume", sg, field, index, time, {x.size(), y.size(), z.size()}, values.data());
}

std::string RunOutput::volume_dataset(const std::string &field, int index, double time,
                                      const std::vector<double> &x, const std::vector<double> &y,
                                      const std::vector<double> &z, int bytes) {
  Impl &m = *impl_;
  if (m.file < 0)
    throw std::logic_error("RunOutput::volume_dataset after finish() or suspend()");
  field_units(field);
  SnapshotGroup &sg = m.group_for("volume", true, 0.0, {x, y, z});
  const std::vector<hsize_t> dims{x.size(), y.size(), z.size()};
  if (bytes == 8)
    m.write_snapshot<double>("volume", sg, field, index, time, dims, nullptr);
  else
    m.write_snapshot<float>("volume", sg, field, index, time, dims, nullptr);
  return "/snapshots/volume/" + field + "/" + index_name(index);
}

void RunOutput::suspend() {
  if (impl_->file < 0)
    throw std::logic_error("RunOutput::suspend: the file is not open");
  const hid_t f = impl_->file;
  impl_->file = -1; // never closed twice
  const std::string error =
      close_hdf5_file(f, impl_->partial, "HDF5 H5Fclose, before the ranks' writes");
  if (!error.empty())
    throw OutputError(error);
}

void RunOutput::flush(const std::string &what, double bytes) {
  if (impl_->file < 0)
    throw std::logic_error("RunOutput::flush: the file is not open");
  errno = 0;
  check(H5Fflush(impl_->file, H5F_SCOPE_LOCAL), "H5Fflush" + (what.empty() ? "" : " of " + what),
        impl_->partial, bytes);
}

void RunOutput::resume() {
  Impl &m = *impl_;
  Hdf5Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate", m.partial), H5Pclose);
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "H5Pset_fclose_degree", m.partial);
  m.file = check(H5Fopen(m.partial.c_str(), H5F_ACC_RDWR, fapl.get()), "H5Fopen", m.partial);
}

void RunOutput::receivers(const std::vector<std::string> &names,
                          const std::vector<double> &positions, const std::vector<double> &time,
                          const std::vector<float> &displacement,
                          const std::vector<float> &velocity) {
  impl_->receivers(names, positions, time, displacement, velocity);
}

void RunOutput::receivers(const std::vector<std::string> &names,
                          const std::vector<double> &positions, const std::vector<double> &time,
                          const std::vector<double> &displacement,
                          const std::vector<double> &velocity) {
  impl_->receivers(names, positions, time, displacement, velocity);
}

template <class T>
void RunOutput::Impl::receivers(const std::vector<std::string> &names,
                                const std::vector<double> &positions,
                                const std::vector<double> &time, const std::vector<T> &displacement,
                                const std::vector<T> &velocity) {
  Impl &m = *this;
  if (m.file < 0)
    throw std::logic_error("RunOutput::receivers after finish()");
  if (m.have_receivers)
    throw std::logic_error("RunOutput::receivers called twice");
  const hsize_t nr = names.size(), nt = time.size();
  require_size(positions.size(), 3 * nr, "receiver positions");
  require_size(displacement.size(), 3 * nr * nt, "receiver displacement");
  if (!velocity.empty())
    require_size(velocity.size(), 3 * nr * nt, "receiver velocity");

  Hdf5Handle g = ensure_group(m.file, "/receivers", m.partial);
  {
    Hdf5Handle type = vlen_string_type(m.partial);
    std::vector<const char *> ptrs;
    for (const auto &n : names)
      ptrs.push_back(n.c_str());
    Hdf5Handle d =
        write_dataset(g.get(), "names", type.get(), type.get(), {nr}, ptrs.data(), m.partial);
  }
  Hdf5Handle p = write_dataset(g.get(), "positions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {nr, 3},
                               positions.data(), m.partial);
  write_attr(p.get(), "units", std::string("m"), m.partial);
  Hdf5Handle t = write_dataset(g.get(), "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {nt},
                               time.data(), m.partial);
  write_attr(t.get(), "units", std::string("s"), m.partial);
  Hdf5Handle u = write_dataset(g.get(), "displacement", Stored<T>::file(), Stored<T>::mem(),
                               {nr, 3, nt}, displacement.data(), m.partial);
  write_attr(u.get(), "units", std::string("m"), m.partial);
  if (!velocity.empty()) {
    Hdf5Handle v = write_dataset(g.get(), "velocity", Stored<T>::file(), Stored<T>::mem(),
                                 {nr, 3, nt}, velocity.data(), m.partial);
    write_attr(v.get(), "units", std::string("m/s"), m.partial);
  }
  m.have_receivers = true;
}

std::string RunOutput::finish() {
  Impl &m = *impl_;
  if (m.finished)
    return m.final_path;
  if (m.file < 0)
    throw std::logic_error("RunOutput::finish after a failed finish()");
  // Everything on disk first, and only then `complete`: a disk that fills
  // up here leaves complete = 0.
  errno = 0;
  check(H5Fflush(m.file, H5F_SCOPE_LOCAL), "H5Fflush", m.partial);
  write_attr(m.file, "complete", 1, m.partial);
  hid_t f = m.file;
  m.file = -1; // even if closing fails, never close twice
  const std::string error = close_hdf5_file(f, m.partial, "HDF5 H5Fclose");
  if (!error.empty())
    throw OutputError(error + "; the output stays '" + m.partial + "'");
  m.reserve.release();

  std::error_code ec;
  fs::rename(m.partial, m.final_path, ec);
  if (ec)
    throw OutputError("output: cannot rename '" + m.partial + "' to '" + m.final_path + "' (" +
                      ec.message() + ")");
  m.finished = true;
  if (m.groups.empty())
    fs::remove(m.xdmf_path,
               ec); // a stale one from an earlier run would mislead
  else
    m.write_xdmf();
  return m.final_path;
}

// XDMF 2 for ParaView ("Xdmf Reader" and "Xdmf3 Reader" both read it).
// XDMF lists dimensions slowest first and its X axis is the fastest one, and
// it cannot transpose: our [x][y][z] volume shows in ParaView with X, Y, Z =
// dlm z, y, x. A plane [a][b] is a 3-D grid [a][b][1] with its one point at
// `through`, so ParaView's X is the plane normal, Y is b and Z is a. The
// singleton must be last: the Xdmf3 reader applies the declared 3-D
// hyperslab to the 2-D dataset, which only works when the first two
// dimensions are the dataset's own.
void RunOutput::Impl::write_xdmf() const {
  const std::string h5name = fs::path(final_path).filename().string();
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n"
    << "<Xdmf Version=\"2.0\">\n"
    << "  <Domain>\n"
    << "    <Information Name=\"axes\" Value=\"ParaView X, Y, Z are dlm z, y, "
       "x for the "
       "volume and normal, b, a for a plane (coord_a, coord_b); lengths in "
       "m\"/>\n";
  for (const auto &[gname, sg] : groups) {
    auto h5item = [&](std::size_t len, const std::string &ds) {
      return "<DataItem Dimensions=\"" + std::to_string(len) +
             "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":/snapshots/" +
             gname + "/" + ds + "</DataItem>";
    };
    // dims slowest first; geometry items in XDMF order VX (fastest), VY, VZ.
    std::string dims, vx, vy, vz;
    if (sg.volume) {
      const auto &c = sg.coords;
      dims = std::to_string(c[0].size()) + " " + std::to_string(c[1].size()) + " " +
             std::to_string(c[2].size());
      vx = h5item(c[2].size(), "coord_z");
      vy = h5item(c[1].size(), "coord_y");
      vz = h5item(c[0].size(), "coord_x");
    } else {
      const auto &c = sg.coords;
      dims = std::to_string(c[0].size()) + " " + std::to_string(c[1].size()) + " 1";
      vx = "<DataItem Dimensions=\"1\" NumberType=\"Float\" Precision=\"8\" "
           "Format=\"XML\">" +
           fmt_double(sg.through) + "</DataItem>";
      vy = h5item(c[1].size(), "coord_b");
      vz = h5item(c[0].size(), "coord_a");
    }
    x << "    <Grid Name=\"" << gname
      << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto &[index, step] : sg.steps) {
      const std::string iname = index_name(index);
      x << "      <Grid Name=\"" << gname << "_" << iname << "\" GridType=\"Uniform\">\n"
        << "        <Time Value=\"" << fmt_double(step.time) << "\"/>\n"
        << "        <Topology TopologyType=\"3DRectMesh\" Dimensions=\"" << dims << "\"/>\n"
        << "        <Geometry GeometryType=\"VXVYVZ\">\n"
        << "          " << vx << "\n"
        << "          " << vy << "\n"
        << "          " << vz << "\n"
        << "        </Geometry>\n";
      for (const auto &field : step.fields)
        x << "        <Attribute Name=\"" << field.name
          << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          << "          <DataItem Dimensions=\"" << dims << "\" NumberType=\"Float\" Precision=\""
          << field.bytes << "\" Format=\"HDF\">" << h5name << ":/snapshots/" << gname << "/"
          << field.name << "/" << iname << "</DataItem>\n"
          << "        </Attribute>\n";
      x << "      </Grid>\n";
    }
    x << "    </Grid>\n";
  }
  x << "  </Domain>\n</Xdmf>\n";

  std::ofstream out(xdmf_path, std::ios::trunc);
  out << x.str();
  out.close();
  if (!out)
    throw OutputError(write_failure(xdmf_path, "the XDMF file", double(x.str().size()), errno));
}

} // namespace dlm
