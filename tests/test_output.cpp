// RunOutput: the HDF5 file read back with the HDF5 C API, the .partial ->
// .h5 protocol, the XDMF text and scripts/check_output.py.
#include <catch2/catch.hpp>

#include "dlm/core/medium.hpp"
#include "dlm/io/output.hpp"

#include <hdf5.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

// A fresh folder under the system temp dir, removed at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("dlm_test_output_" + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// Read-only open. CLOSE_STRONG matches RunOutput's own access list, which
// HDF5 requires to open a file this process already has open (.partial).
struct File {
  hid_t id = -1;
  explicit File(const std::string &p) {
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
    id = H5Fopen(p.c_str(), H5F_ACC_RDONLY, fapl);
    H5Pclose(fapl);
    INFO(p);
    REQUIRE(id >= 0);
  }
  ~File() { H5Fclose(id); }
};

int read_int_attr(hid_t obj, const char *name) {
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  REQUIRE(a >= 0);
  int v = -1;
  REQUIRE(H5Aread(a, H5T_NATIVE_INT, &v) >= 0);
  H5Aclose(a);
  return v;
}

double read_double_attr(hid_t obj, const char *name) {
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  REQUIRE(a >= 0);
  double v = -1;
  REQUIRE(H5Aread(a, H5T_NATIVE_DOUBLE, &v) >= 0);
  H5Aclose(a);
  return v;
}

std::string read_string_attr(hid_t obj, const char *name) {
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  REQUIRE(a >= 0);
  hid_t t = H5Aget_type(a);
  REQUIRE(H5Tis_variable_str(t) > 0);
  char *s = nullptr;
  REQUIRE(H5Aread(a, t, &s) >= 0);
  std::string out = s ? s : "";
  H5free_memory(s);
  H5Tclose(t);
  H5Aclose(a);
  return out;
}

hid_t open_obj(hid_t file, const std::string &path) {
  hid_t o = H5Oopen(file, path.c_str(), H5P_DEFAULT);
  INFO(path);
  REQUIRE(o >= 0);
  return o;
}

std::vector<hsize_t> shape_of(hid_t file, const std::string &path) {
  hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  INFO(path);
  REQUIRE(d >= 0);
  hid_t s = H5Dget_space(d);
  int rank = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  H5Dclose(d);
  return dims;
}

template <class T> std::vector<T> read_all(hid_t file, const std::string &path, hid_t type) {
  hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  INFO(path);
  REQUIRE(d >= 0);
  hid_t s = H5Dget_space(d);
  std::vector<T> v(H5Sget_simple_extent_npoints(s));
  REQUIRE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  H5Sclose(s);
  H5Dclose(d);
  return v;
}

bool exists(hid_t file, const std::string &path) {
  return H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0;
}

std::string slurp(const fs::path &p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string &hay, const std::string &needle) {
  std::size_t n = 0;
  for (auto pos = hay.find(needle); pos != std::string::npos; pos = hay.find(needle, pos + 1))
    ++n;
  return n;
}

std::vector<float> ramp(std::size_t n, float scale) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = scale * (static_cast<float>(i) - 0.5f * static_cast<float>(n));
  return v;
}

// The run every test writes: grids x (4), y (3), z (2); planes xy and xz,
// one volume snapshot, 3 receivers with 5 samples.
struct Sample {
  std::vector<double> x{0.0, 5.0, 10.0, 15.0}, y{-5.0, 0.0, 5.0}, z{0.0, 5.0};
  std::vector<float> xy = ramp(4 * 3, 1e-6f), xz = ramp(4 * 2, -2e-6f),
                     vol = ramp(4 * 3 * 2, 3e-3f);
  std::vector<std::string> names{"r1", "station-2", "r3"};
  std::vector<double> pos{0, 0, 0, 5, -5, 0, 15, 5, 5};
  std::vector<double> t{0.0, 0.001, 0.002, 0.003, 0.004};
  std::vector<float> disp = ramp(3 * 3 * 5, 1e-7f), vel = ramp(3 * 3 * 5, 1e-4f);

  void write(dlm::RunOutput &out) const {
    out.attribute("scene", "[medium]\nvp = 3000\n");
    out.attribute("dt", 0.001);
    out.snapshot_plane("xy", 5.0, "ux", 3, 0.16, x, y, xy);
    out.snapshot_plane("xz", 0.0, "ux", 3, 0.16, x, z, xz);
    out.snapshot_volume("vx", 3, 0.16, x, y, z, vol);
    out.receivers(names, pos, t, disp, vel);
  }
};

// An interpreter that has h5py: python3 first, then Debian's own (a pyenv
// python3 on PATH often lacks the Debian python3-h5py package).
std::string python_with_h5py() {
  for (const char *py : {"python3", "/usr/bin/python3"}) {
    std::string cmd = std::string(py) + " -c \"import h5py\" >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0)
      return py;
  }
  return "";
}

fs::path source_dir() {
#ifdef DLM_SOURCE_DIR
  return fs::path(DLM_SOURCE_DIR);
#else
  // CMake compiles with absolute source paths: tests/test_output.cpp -> root.
  fs::path here(__FILE__);
  return here.is_absolute() ? here.parent_path().parent_path() : fs::path();
#endif
}

} // namespace

TEST_CASE("RunOutput writes the documented schema and renames on finish", "[output]") {
  TempDir tmp;
  const fs::path dir = tmp.path / "nested" / "out";
  Sample s;
  std::string final_path;
  {
    dlm::RunOutput out(dir.string(), "run");
    REQUIRE(fs::is_directory(dir));
    CHECK(out.partial_path() == (dir / "run.h5.partial").string());
    s.write(out);

    // Before finish: only the .partial, and it says incomplete.
    CHECK(fs::exists(dir / "run.h5.partial"));
    CHECK_FALSE(fs::exists(dir / "run.h5"));
    CHECK_FALSE(fs::exists(dir / "run.xdmf"));
    {
      File f(out.partial_path());
      CHECK(read_int_attr(f.id, "complete") == 0);
    }
    final_path = out.finish();
    CHECK(out.finish() == final_path); // idempotent
  }
  CHECK(final_path == (dir / "run.h5").string());
  CHECK_FALSE(fs::exists(dir / "run.h5.partial"));
  REQUIRE(fs::exists(final_path));

  File f(final_path);
  CHECK(read_int_attr(f.id, "complete") == 1);
  CHECK(read_string_attr(f.id, "dlm_version") == DLM_VERSION);
  CHECK(read_string_attr(f.id, "scene") == "[medium]\nvp = 3000\n");
  CHECK(read_double_attr(f.id, "dt") == 0.001);

  SECTION("plane and volume snapshots") {
    CHECK(shape_of(f.id, "/snapshots/xy/ux/000003") == std::vector<hsize_t>{4, 3});
    CHECK(shape_of(f.id, "/snapshots/xz/ux/000003") == std::vector<hsize_t>{4, 2});
    CHECK(shape_of(f.id, "/snapshots/volume/vx/000003") == std::vector<hsize_t>{4, 3, 2});
    CHECK(read_all<float>(f.id, "/snapshots/xy/ux/000003", H5T_NATIVE_FLOAT) == s.xy);
    CHECK(read_all<float>(f.id, "/snapshots/xz/ux/000003", H5T_NATIVE_FLOAT) == s.xz);
    CHECK(read_all<float>(f.id, "/snapshots/volume/vx/000003", H5T_NATIVE_FLOAT) == s.vol);
    CHECK(read_all<double>(f.id, "/snapshots/xy/coord_a", H5T_NATIVE_DOUBLE) == s.x);
    CHECK(read_all<double>(f.id, "/snapshots/xy/coord_b", H5T_NATIVE_DOUBLE) == s.y);
    CHECK(read_all<double>(f.id, "/snapshots/xz/coord_b", H5T_NATIVE_DOUBLE) == s.z);
    CHECK(read_all<double>(f.id, "/snapshots/volume/coord_x", H5T_NATIVE_DOUBLE) == s.x);
    CHECK(read_all<double>(f.id, "/snapshots/volume/coord_y", H5T_NATIVE_DOUBLE) == s.y);
    CHECK(read_all<double>(f.id, "/snapshots/volume/coord_z", H5T_NATIVE_DOUBLE) == s.z);

    // Stored as float32 in the file, not just converted on read.
    hid_t d = H5Dopen2(f.id, "/snapshots/xy/ux/000003", H5P_DEFAULT);
    hid_t t = H5Dget_type(d);
    CHECK(H5Tequal(t, H5T_IEEE_F32LE) > 0);
    H5Tclose(t);

    CHECK(read_double_attr(d, "time") == 0.16);
    CHECK(read_double_attr(d, "through") == 5.0);
    CHECK(read_string_attr(d, "units") == "m");
    CHECK(read_string_attr(d, "plane") == "xy");
    H5Dclose(d);

    hid_t v = open_obj(f.id, "/snapshots/volume/vx/000003");
    CHECK(read_string_attr(v, "units") == "m/s");
    CHECK(read_string_attr(v, "plane") == "volume");
    CHECK(read_double_attr(v, "time") == 0.16);
    H5Oclose(v);

    hid_t c = open_obj(f.id, "/snapshots/xz/coord_a");
    CHECK(read_string_attr(c, "units") == "m");
    H5Oclose(c);
  }

  SECTION("receivers") {
    CHECK(shape_of(f.id, "/receivers/names") == std::vector<hsize_t>{3});
    CHECK(shape_of(f.id, "/receivers/positions") == std::vector<hsize_t>{3, 3});
    CHECK(shape_of(f.id, "/receivers/time") == std::vector<hsize_t>{5});
    CHECK(shape_of(f.id, "/receivers/displacement") == std::vector<hsize_t>{3, 3, 5});
    CHECK(shape_of(f.id, "/receivers/velocity") == std::vector<hsize_t>{3, 3, 5});
    CHECK(read_all<double>(f.id, "/receivers/positions", H5T_NATIVE_DOUBLE) == s.pos);
    CHECK(read_all<double>(f.id, "/receivers/time", H5T_NATIVE_DOUBLE) == s.t);
    CHECK(read_all<float>(f.id, "/receivers/displacement", H5T_NATIVE_FLOAT) == s.disp);
    CHECK(read_all<float>(f.id, "/receivers/velocity", H5T_NATIVE_FLOAT) == s.vel);

    hid_t d = H5Dopen2(f.id, "/receivers/names", H5P_DEFAULT);
    REQUIRE(d >= 0);
    hid_t t = H5Dget_type(d);
    REQUIRE(H5Tis_variable_str(t) > 0);
    std::vector<char *> raw(3, nullptr);
    REQUIRE(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) >= 0);
    std::vector<std::string> names(raw.begin(), raw.end());
    CHECK(names == s.names);
    hid_t sp = H5Dget_space(d);
    H5Dvlen_reclaim(t, sp, H5P_DEFAULT, raw.data());
    H5Sclose(sp);
    H5Tclose(t);
    H5Dclose(d);
  }

  SECTION("xdmf describes every snapshot") {
    const std::string x = slurp(dir / "run.xdmf");
    REQUIRE_FALSE(x.empty());
    CHECK(x.rfind("<?xml", 0) == 0);
    CHECK(count(x, "<Grid ") == count(x, "</Grid>"));
    CHECK(count(x, "CollectionType=\"Temporal\"") == 3);
    CHECK(count(x, "TopologyType=\"3DRectMesh\"") == 3);
    CHECK(count(x, "GeometryType=\"VXVYVZ\"") == 3);
    CHECK(x.find("<Time Value=\"0.16\"/>") != std::string::npos);
    // Relative paths, so the folder can be moved as a whole.
    CHECK(x.find(">run.h5:/snapshots/xy/ux/000003<") != std::string::npos);
    CHECK(x.find(">run.h5:/snapshots/xz/ux/000003<") != std::string::npos);
    CHECK(x.find(">run.h5:/snapshots/volume/vx/000003<") != std::string::npos);
    CHECK(x.find(">run.h5:/snapshots/volume/coord_z<") != std::string::npos);
    // Planes are 3-D with one point along the normal; the volume is nx ny nz.
    CHECK(count(x, "Dimensions=\"4 3 1\"") == 2);                      // xy: topology + attribute
    CHECK(count(x, "Dimensions=\"4 2 1\"") == 2);                      // xz
    CHECK(count(x, "Dimensions=\"4 3 2\"") == 2);                      // volume
    CHECK(x.find("Format=\"XML\">5</DataItem>") != std::string::npos); // xy through
  }
}

TEST_CASE("RunOutput left unfinished stays .partial with complete = 0", "[output]") {
  TempDir tmp;
  Sample s;
  {
    dlm::RunOutput out(tmp.path.string(), "killed");
    out.snapshot_plane("xz", 0.0, "uz", 0, 0.0, s.x, s.z, s.xz);
  } // no finish(): as if the run had been interrupted
  CHECK(fs::exists(tmp.path / "killed.h5.partial"));
  CHECK_FALSE(fs::exists(tmp.path / "killed.h5"));
  CHECK_FALSE(fs::exists(tmp.path / "killed.xdmf"));
  File f((tmp.path / "killed.h5.partial").string());
  CHECK(read_int_attr(f.id, "complete") == 0);
  CHECK(read_all<float>(f.id, "/snapshots/xz/uz/000000", H5T_NATIVE_FLOAT) == s.xz);
}

TEST_CASE("RunOutput refuses an unusable folder with an InputError", "[output]") {
  TempDir tmp;
  const fs::path plain = tmp.path / "plain_file";
  std::ofstream(plain) << "x";
  const std::string bad = (plain / "sub").string();
  try {
    dlm::RunOutput out(bad, "run");
    FAIL("no InputError for " << bad);
  } catch (const dlm::InputError &e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(msg.rfind("output.folder: '" + bad + "'", 0) == 0);
    CHECK(msg.find("allowed: a writable folder") != std::string::npos);
  }
  CHECK_THROWS_AS(dlm::RunOutput(plain.string(), "run"), dlm::InputError);
  CHECK_THROWS_AS(dlm::RunOutput(tmp.path.string(), "a/b"), dlm::InputError);
}

TEST_CASE("RunOutput reports misuse and HDF5 failures as exceptions", "[output]") {
  TempDir tmp;
  Sample s;
  dlm::RunOutput out(tmp.path.string(), "bad");
  out.snapshot_plane("xy", 5.0, "ux", 1, 0.1, s.x, s.y, s.xy);
  // Same dataset twice: H5Dcreate fails, which must surface as runtime_error.
  CHECK_THROWS_AS(out.snapshot_plane("xy", 5.0, "ux", 1, 0.1, s.x, s.y, s.xy), std::runtime_error);
  CHECK_THROWS_AS(out.snapshot_plane("xy", 5.0, "uy", 1, 0.1, s.x, s.y, s.xz),
                  std::invalid_argument); // wrong size
  CHECK_THROWS_AS(out.snapshot_plane("xy", 5.0, "uy", 2, 0.2, s.x, s.z, s.xz),
                  std::invalid_argument); // other coordinates for the same plane
  CHECK_THROWS_AS(out.snapshot_plane("ab", 5.0, "ux", 1, 0.1, s.x, s.y, s.xy),
                  std::invalid_argument);
  CHECK_THROWS_AS(out.snapshot_plane("xy", 5.0, "p", 2, 0.2, s.x, s.y, s.xy),
                  std::invalid_argument);
  CHECK_THROWS_AS(out.receivers(s.names, s.pos, s.t, s.vel, {1.0f}), std::invalid_argument);
  out.finish();
  CHECK_THROWS_AS(out.attribute("late", 1.0), std::logic_error);
}

TEST_CASE("RunOutput without snapshots writes no xdmf", "[output]") {
  TempDir tmp;
  Sample s;
  std::ofstream(tmp.path / "quiet.xdmf") << "stale";
  dlm::RunOutput out(tmp.path.string(), "quiet");
  out.receivers(s.names, s.pos, s.t, s.disp, {});
  out.finish();
  CHECK(fs::exists(tmp.path / "quiet.h5"));
  CHECK_FALSE(fs::exists(tmp.path / "quiet.xdmf"));
  File f((tmp.path / "quiet.h5").string());
  CHECK_FALSE(exists(f.id, "/receivers/velocity"));
  CHECK_FALSE(exists(f.id, "/snapshots"));
}

TEST_CASE("scripts/check_output.py accepts a finished file", "[output]") {
  const std::string py = python_with_h5py();
  if (py.empty()) {
    WARN("no python3 with h5py: check_output.py not run");
    return;
  }
  const fs::path script = source_dir() / "scripts" / "check_output.py";
  if (source_dir().empty() || !fs::exists(script)) {
    WARN("scripts/check_output.py not found (define DLM_SOURCE_DIR): not run");
    return;
  }
  TempDir tmp;
  Sample s;
  std::string h5;
  {
    dlm::RunOutput out(tmp.path.string(), "run");
    s.write(out);
    h5 = out.finish();
  }
  auto run = [&](const std::string &file) {
    std::string cmd = py + " '" + script.string() + "' '" + file + "' >/dev/null 2>&1";
    int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  CHECK(run(h5) == 0);

  // An unfinished file must be refused.
  {
    dlm::RunOutput out(tmp.path.string(), "partial");
    s.write(out);
  }
  CHECK(run((tmp.path / "partial.h5.partial").string()) != 0);
}
