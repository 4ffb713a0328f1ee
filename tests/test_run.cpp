// Whole runs from scene text: symmetry of seismograms, refusals, model files.
#include "dlm/run/run.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace dlm;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string &name) {
  const fs::path d = fs::temp_directory_path() / ("dlm_test_run_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string base_scene(const fs::path &out, const std::string &media,
                       const std::string &extra = "") {
  return "[grid]\nspacing = 10.0\npoints = [40, 40, 40]\n"
         "[time]\nduration = 0.08\n" +
         media +
         "[[source]]\ntype = \"force\"\nposition = [200.0, 200.0, 200.0]\n"
         "direction = [0.0, 0.0, 1.0]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 15.0\n"
         "[boundary]\nthickness = 8\n"
         "[[receiver]]\nname = \"xp\"\nposition = [260.0, 200.0, 200.0]\n"
         "[[receiver]]\nname = \"xm\"\nposition = [140.0, 200.0, 200.0]\n"
         "[[receiver]]\nname = \"yp\"\nposition = [200.0, 260.0, 200.0]\n"
         "[[receiver]]\nname = \"ym\"\nposition = [200.0, 140.0, 200.0]\n"
         "[snapshots]\ntimes = [0.04]\nplanes = [\"xz\"]\nfields = [\"uz\", \"vz\"]\n"
         "[output]\nfolder = \"" +
         out.string() + "\"\nprefix = \"t\"\n" + extra;
}

const std::string kIso =
    "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1700.0\nrho = 2400.0\n";

std::vector<float> read_floats(const std::string &file, const std::string &ds,
                               std::vector<hsize_t> *dims = nullptr) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t sp = H5Dget_space(d);
  std::vector<hsize_t> n(H5Sget_simple_extent_ndims(sp));
  H5Sget_simple_extent_dims(sp, n.data(), nullptr);
  hsize_t total = 1;
  for (auto x : n)
    total *= x;
  std::vector<float> v(total);
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  if (dims)
    *dims = n;
  return v;
}

void write_model(const fs::path &file, const std::vector<hsize_t> &dims, double vp, double rho,
                 bool with_nan = false, bool with_rho = true) {
  const hid_t f = H5Fcreate(file.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t total = 1;
  for (auto x : dims)
    total *= x;
  for (auto [name, value] : {std::pair{"vp", vp}, {"rho", rho}}) {
    if (!with_rho && std::string(name) == "rho")
      continue;
    std::vector<double> v(total, value);
    if (with_nan && std::string(name) == "vp")
      v[total / 2] = NAN;
    const hid_t sp = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    const hid_t d =
        H5Dcreate2(f, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(sp);
  }
  const double spacing[3] = {20, 20, 20};
  const hsize_t three = 3;
  const hid_t asp = H5Screate_simple(1, &three, nullptr);
  const hid_t at = H5Acreate2(f, "spacing", H5T_NATIVE_DOUBLE, asp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(at, H5T_NATIVE_DOUBLE, spacing);
  H5Aclose(at);
  H5Sclose(asp);
  H5Fclose(f);
}

// The stored size (bytes) of a float dataset, and its values read as double.
std::vector<double> read_doubles(const std::string &file, const std::string &ds,
                                 std::size_t *stored_bytes) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t t = H5Dget_type(d);
  REQUIRE(H5Tget_class(t) == H5T_FLOAT);
  *stored_bytes = H5Tget_size(t);
  const hid_t sp = H5Dget_space(d);
  std::vector<double> v(std::size_t(H5Sget_simple_extent_npoints(sp)));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

} // namespace

TEST_CASE("a vertical force in an isotropic medium gives symmetric seismograms", "[run]") {
  const fs::path out = temp_dir("sym");
  std::ostringstream log;
  const RunResult r = run_scene(parse_scene(base_scene(out, kIso), "sym"), log);
  INFO(log.str());
  REQUIRE(fs::exists(r.output));
  std::vector<hsize_t> dims;
  const auto u = read_floats(r.output, "/receivers/displacement", &dims);
  REQUIRE(dims.size() == 3);
  CHECK(dims[0] == 4);
  CHECK(dims[1] == 3);
  const hsize_t nt = dims[2];
  auto at = [&](int rec, int c, hsize_t t) { return double(u[(rec * 3 + c) * nt + t]); };
  double peak = 0, worst_sym = 0, worst_anti = 0;
  for (hsize_t t = 0; t < nt; ++t) {
    peak = std::max(peak, std::abs(at(0, 2, t)));
    // Mirror x -> -x and the 90-degree rotation about z are symmetries of the
    // lattice, the medium and the source: uz is even, ux is odd under x -> -x.
    worst_sym =
        std::max({worst_sym, std::abs(at(0, 2, t) - at(1, 2, t)),
                  std::abs(at(0, 2, t) - at(2, 2, t)), std::abs(at(2, 2, t) - at(3, 2, t))});
    worst_anti = std::max(worst_anti, std::abs(at(0, 0, t) + at(1, 0, t)));
  }
  REQUIRE(peak > 0);
  CHECK(worst_sym < 1e-4 * peak);
  CHECK(worst_anti < 1e-4 * peak);
  // Snapshots: displacement and velocity written.
  CHECK(read_floats(r.output, "/snapshots/xz/uz/000000").size() == 40 * 40);
  CHECK(read_floats(r.output, "/snapshots/xz/vz/000000").size() == 40 * 40);
  CHECK(log.str().find("bytes per particle") != std::string::npos);
}

// A cube of n points (spacing 10 m; 3 n / 2 even, so that the source sits on
// a site in every size) with the source at its centre and two
// receivers 60 m from it along x and along the diagonal (1, 1, 1) / sqrt(3)
// in x, y; 0.14 s, long enough for the echo of an 8-site layer to come back.
static std::string echo_scene(const fs::path &out, int n, const std::string &boundary) {
  const double c = 10.0 * (n / 2);
  auto at = [&](double dx, double dy, double dz) {
    return "[" + std::to_string(c + dx) + ", " + std::to_string(c + dy) + ", " +
           std::to_string(c + dz) + "]";
  };
  return "[grid]\nspacing = 10.0\npoints = [" + std::to_string(n) + ", " + std::to_string(n) +
         ", " + std::to_string(n) + "]\n[time]\nduration = 0.14\n" +
         "[lattice]\nprecision = \"double\"\n" + kIso +
         "[[source]]\ntype = \"force\"\nposition = " + at(0, 0, 0) +
         "\ndirection = [0.0, 0.0, 1.0]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 15.0\n" +
         "[boundary]\n" + boundary + "[[receiver]]\nname = \"x\"\nposition = " + at(60, 0, 0) +
         "\n[[receiver]]\nname = \"d\"\nposition = " + at(40, 40, 40) + "\n[output]\nfolder = \"" +
         out.string() + "\"\nprefix = \"t\"\n";
}

// boundary.absorber = "pml" against the sponge over the same 8 sites, both
// against the same receivers in a box too large for any echo to return
// within the window (the reference): the PML's misfit is the smaller.
TEST_CASE("a scene's PML leaves less echo than the sponge over the same sites", "[run][pml]") {
  std::ostringstream log;
  auto misfit_of = [&](const std::string &boundary, double &peak) {
    const fs::path out = temp_dir("echo"), ref = temp_dir("echo_ref");
    const RunResult r = run_scene(parse_scene(echo_scene(out, 32, boundary), "echo"), log);
    const RunResult q =
        run_scene(parse_scene(echo_scene(ref, 84, "thickness = 8\n"), "reference"), log);
    std::size_t bytes = 0;
    const auto u = read_doubles(r.output, "/receivers/displacement", &bytes);
    const auto v = read_doubles(q.output, "/receivers/displacement", &bytes);
    REQUIRE(u.size() == v.size());
    double num = 0, den = 0;
    peak = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      num += (u[i] - v[i]) * (u[i] - v[i]);
      den += v[i] * v[i];
      peak = std::max(peak, std::abs(v[i]));
    }
    return std::sqrt(num / den);
  };
  double peak = 0;
  const double sponge = misfit_of("thickness = 8\n", peak);
  const double pml = misfit_of("thickness = 8\nabsorber = \"pml\"\n", peak);
  INFO("relative L2 misfit against the large box: sponge " << sponge << ", PML " << pml);
  REQUIRE(peak > 0);
  CHECK(log.str().find("absorbing layers: PML, 8 sites on x- x+ y- y+ z- z+") != std::string::npos);
  // Measured: sponge 0.077, PML 0.0066 (the octahedral form; the positive
  // form, which isotropic scenes had before, 0.0030).
  CHECK(pml < 0.25 * sponge);
  CHECK(pml < 0.01);
}

// The PML's positive form is exact only over one uniform medium: with
// several in the layers the run falls back to the sponge over the same
// sites, and says so (and why).
TEST_CASE("a PML over more media than it handles falls back to the sponge and says so",
          "[run][pml]") {
  const fs::path out = temp_dir("fallback");
  std::string media = kIso;
  for (int q = 0; q < 10; ++q)
    media += "[[medium]]\nregion = \"layer\"\nz_top = " + std::to_string(40.0 * q) +
             "\nz_bottom = " + std::to_string(40.0 * (q + 1)) +
             "\ntype = \"isotropic\"\nvp = 3000.0\nvs = " + std::to_string(1500.0 + 30 * q) +
             "\nrho = 2400.0\n";
  std::ostringstream log;
  const RunResult r = run_scene(
      parse_scene(base_scene(out, media, "") + "", "fallback", {"boundary.absorber=\"pml\""}), log);
  INFO(log.str());
  REQUIRE(fs::exists(r.output));
  CHECK(log.str().find("absorbing layers: sponge (strength 15), 8 sites") != std::string::npos);
  CHECK(log.str().find("instead of the PML asked for") != std::string::npos);
  CHECK(log.str().find("needs one uniform medium in its layers") != std::string::npos);
  // 8 sites, under the sponge's default 30: the log says the default absorbs better.
  CHECK(log.str().find("a sponge of 8 sites echoes up to 10x more than the default one of 30") !=
        std::string::npos);
}

// boundary.absorber = "pml" over one anisotropic medium: the octahedral PML,
// multi-axial at the ratio the lattice asks for where one holds (VTI tilted
// by 60 degrees: 1.2 x 0.080), and the sponge, with the reason, where none
// does (Igel's medium in the Voigt order: 0.47).
TEST_CASE("a PML over an anisotropic medium is multi-axial where that holds, else the sponge",
          "[run][pml]") {
  const std::string vti = "[[medium]]\ntype = \"vti\"\nvp0 = 3000.0\nvs0 = 1500.0\nrho = "
                          "2200.0\nepsilon = 0.2\ndelta = 0.1\ngamma = 0.15\ntilt = 60.0\n"
                          "azimuth = 20.0\n",
                    igel = "[[medium]]\ntype = \"igel1995\"\nvp = 3000.0\nrho = 2000.0\n"
                           "order = \"voigt\"\n";
  for (const bool held : {true, false}) {
    const fs::path out = temp_dir(held ? "aniso_pml" : "aniso_sponge");
    std::ostringstream log;
    const RunResult r = run_scene(parse_scene(base_scene(out, held ? vti : igel), "aniso",
                                              {"boundary.absorber=\"pml\"", "time.duration=0.04"}),
                                  log);
    INFO(log.str());
    REQUIRE(fs::exists(r.output));
    if (held) {
      CHECK(log.str().find("absorbing layers: PML, 8 sites") != std::string::npos);
      CHECK(log.str().find("multi-axial damping 0.096 (over this medium a layer grows below "
                           "0.08") != std::string::npos);
    } else {
      CHECK(log.str().find("absorbing layers: sponge") != std::string::npos);
      CHECK(log.str().find("grows unless it damps the other axes at 0.468") != std::string::npos);
    }
  }
}

TEST_CASE("a time step above the certified limit is refused", "[run]") {
  const fs::path out = temp_dir("dt");
  std::ostringstream log;
  const Scene s = parse_scene(base_scene(out, kIso), "dt", {"time.dt=0.01"});
  REQUIRE_THROWS_WITH(run_scene(s, log), Catch::Contains("time.dt") && Catch::Contains("0.01") &&
                                             Catch::Contains("dt_max"));
  CHECK_FALSE(fs::exists(out / "t.h5"));
}

TEST_CASE("a run's time step is planned unless time.dt or time.dt_fraction is given", "[run]") {
  // vp 3000 at a = 10 m: dt_max = 1.069 a / vp (the certified Courant number).
  const double dt_max = 1.069 * 10 / 3000, duration = 0.08;
  auto run = [&](const std::string &name, const std::vector<std::string> &set) {
    const fs::path out = temp_dir(name);
    std::ostringstream log;
    const RunResult r = run_scene(parse_scene(base_scene(out, kIso), name, set), log);
    return std::make_pair(r.steps, log.str());
  };
  // Planned: the receivers, 1.5 S wavelengths away, are predicted to meet accuracy.target
  // at the margin.
  const auto [steps, log] = run("dt_planned", {});
  CHECK(steps == long(std::ceil(duration / (kDtMargin * dt_max) - 1e-9)));
  CHECK_THAT(log, Catch::Contains("(0.900 of the certified dt_max") &&
                      Catch::Contains("0.900 of the stability limit, the certified dt_max") &&
                      Catch::Contains("planned: the largest of the fractions 0.30-0.90 whose "
                                      "predicted misfit"));
  const auto [steps_f, log_f] = run("dt_fraction", {"time.dt_fraction=0.5"});
  CHECK(steps_f == long(std::ceil(duration / (0.5 * dt_max) - 1e-9)));
  CHECK_THAT(log_f, Catch::Contains("(0.500 of the certified dt_max") &&
                        Catch::Contains("time.dt_fraction given (an override of the plan)"));
  const auto [steps_d, log_d] = run("dt_given", {"time.dt=0.002", "time.dt_fraction=0.5"});
  CHECK(steps_d == 40);
  CHECK_THAT(log_d, Catch::Contains("dt = 0.002 s") &&
                        Catch::Contains("time.dt given (an override of the plan)"));
}

TEST_CASE("a lattice-unstable medium in a scene is refused before running", "[run]") {
  const fs::path out = temp_dir("unstable");
  std::ostringstream log;
  const std::string vti = "[[medium]]\ntype = \"vti\"\nvp0 = 3000.0\nvs0 = 1000.0\nrho = 2000.0\n"
                          "epsilon = 0.4\ndelta = 0.0\ngamma = 0.0\n";
  REQUIRE_THROWS_WITH(run_scene(parse_scene(base_scene(out, vti), "unstable"), log),
                      Catch::Contains("medium[0]") && Catch::Contains("positive definite, but"));
  CHECK_FALSE(fs::exists(out / "t.h5"));
}

TEST_CASE("model files: scaled medium runs, bad files are refused", "[run]") {
  const fs::path out = temp_dir("model");
  auto scene_with = [&](const fs::path &model) {
    return base_scene(out,
                      "[model]\nfile = \"" + model.string() +
                          "\"\nmode = \"scale\"\nbase = { type = \"igel1995\", vp = 3000.0, rho = "
                          "2000.0, order = \"paper\" }\n");
  };
  std::ostringstream log;
  const fs::path good = out / "good.h5";
  write_model(good, {20, 20, 20}, 3000.0, 2000.0);
  const RunResult r = run_scene(parse_scene(scene_with(good), "model"), log);
  CHECK(fs::exists(r.output));
  CHECK(log.str().find("scaled") != std::string::npos);

  const fs::path flat = out / "flat.h5";
  write_model(flat, {20, 400}, 3000.0, 2000.0);
  REQUIRE_THROWS_WITH(run_scene(parse_scene(scene_with(flat), "model"), log),
                      Catch::Contains("model.file") && Catch::Contains("rank 2"));
  const fs::path norho = out / "norho.h5";
  write_model(norho, {20, 20, 20}, 3000.0, 2000.0, false, false);
  REQUIRE_THROWS_WITH(run_scene(parse_scene(scene_with(norho), "model"), log),
                      Catch::Contains("model.file") && Catch::Contains("no dataset 'rho'"));
  const fs::path nan = out / "nan.h5";
  write_model(nan, {20, 20, 20}, 3000.0, 2000.0, true);
  REQUIRE_THROWS_WITH(run_scene(parse_scene(scene_with(nan), "model"), log),
                      Catch::Contains("model.file") && Catch::Contains("nan") &&
                          Catch::Contains("> 0"));
  const fs::path neg = out / "neg.h5";
  write_model(neg, {20, 20, 20}, -3000.0, 2000.0);
  REQUIRE_THROWS_WITH(run_scene(parse_scene(scene_with(neg), "model"), log),
                      Catch::Contains("model.file") && Catch::Contains("-3000"));
  CHECK_FALSE(fs::exists(out / "t.h5.partial"));
}

TEST_CASE("a scene too large for memory is refused before allocating", "[run]") {
  const fs::path out = temp_dir("huge");
  std::ostringstream log;
  const Scene s = parse_scene(base_scene(out, kIso), "huge", {"grid.points=[20000, 20000, 20000]"});
  REQUIRE_THROWS_WITH(run_scene(s, log), Catch::Contains("grid.points") && Catch::Contains("GiB") &&
                                             Catch::Contains("available"));
  CHECK_FALSE(fs::exists(out / "t.h5"));
}

TEST_CASE("lattice.kernel = portable runs the scene as the host kernels do", "[run][portable]") {
  std::vector<std::vector<float>> u;
  for (const char *kernel : {"host", "portable"}) {
    const fs::path out = temp_dir(std::string("kernel_") + kernel);
    std::ostringstream log;
    const RunResult r = run_scene(
        parse_scene(base_scene(out, kIso, "[lattice]\nkernel = \"" + std::string(kernel) + "\"\n"),
                    kernel),
        log);
    INFO(log.str());
    CHECK(log.str().find(std::string(kernel) + " family") != std::string::npos);
    u.push_back(read_floats(r.output, "/receivers/displacement"));
  }
  REQUIRE(u[0].size() == u[1].size());
  double peak = 0, worst = 0;
  for (std::size_t q = 0; q < u[0].size(); ++q) {
    peak = std::max(peak, double(std::abs(u[0][q])));
    worst = std::max(worst, double(std::abs(u[0][q] - u[1][q])));
  }
  INFO("max difference " << worst << " of peak " << peak);
  REQUIRE(peak > 0);
  CHECK(worst < 1e-5 * peak);
  std::ostringstream log;
  REQUIRE_THROWS_WITH(run_scene(parse_scene(base_scene(temp_dir("kernel_bad"), kIso,
                                                       "[lattice]\nkernel = \"gpu\"\n"),
                                            "bad"),
                                log),
                      Catch::Contains("lattice.kernel") && Catch::Contains("\"gpu\"") &&
                          Catch::Contains("\"portable\""));
}

namespace {

std::string read_text(const fs::path &p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace

TEST_CASE("a run in double precision stores float64 traces and snapshots", "[run][output]") {
  // A small box: 10 steps reach the receivers' neighbourhood through the
  // source's spread, enough for values far from float's grid.
  const std::string small =
      "[grid]\nspacing = 10.0\npoints = [16, 16, 16]\n[time]\nduration = 0.01\ndt = 0.0005\n" +
      kIso +
      "[[source]]\ntype = \"force\"\nposition = [75.0, 75.0, 75.0]\n"
      "direction = [0.0, 0.0, 1.0]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 40.0\n"
      "t0 = 0.0\n[boundary]\nthickness = 0\n"
      "[[receiver]]\nname = \"near\"\nposition = [85.0, 75.0, 75.0]\n"
      "[[receiver]]\nname = \"far\"\nposition = [105.0, 75.0, 75.0]\n"
      "[snapshots]\ntimes = [0.005]\nplanes = [\"xz\"]\nfields = [\"uz\"]\nvolume = true\n";
  std::map<std::string, std::map<std::string, std::vector<double>>> v;
  for (const char *prec : {"float", "double"}) {
    const fs::path out = temp_dir(std::string("precision_") + prec);
    std::ostringstream log;
    const Scene s =
        parse_scene(small + "[lattice]\nprecision = \"" + prec + "\"\n[output]\nfolder = \"" +
                        out.string() + "\"\nprefix = \"p\"\n",
                    prec);
    const RunResult r = run_scene(s, log);
    INFO(log.str());
    const std::size_t want = std::string(prec) == "double" ? 8 : 4;
    for (const char *ds : {"/receivers/displacement", "/receivers/velocity",
                           "/snapshots/xz/uz/000000", "/snapshots/volume/uz/000000"}) {
      INFO(prec << " " << ds);
      std::size_t bytes = 0;
      v[prec][ds] = read_doubles(r.output, ds, &bytes);
      CHECK(bytes == want);
    }
    const std::string xdmf = read_text(out / "p.xdmf");
    const std::string field_item = "NumberType=\"Float\" Precision=\"" + std::to_string(want) +
                                   "\" Format=\"HDF\">p.h5:/snapshots/xz/uz/000000";
    CHECK(xdmf.find(field_item) != std::string::npos);
  }
  for (const char *ds : {"/receivers/displacement", "/receivers/velocity",
                         "/snapshots/xz/uz/000000", "/snapshots/volume/uz/000000"}) {
    INFO(ds);
    const auto &f = v["float"][ds], &d = v["double"][ds];
    REQUIRE(f.size() == d.size());
    double peak = 0, worst = 0;
    std::size_t off_float_grid = 0;
    for (std::size_t q = 0; q < d.size(); ++q) {
      peak = std::max(peak, std::abs(d[q]));
      worst = std::max(worst, std::abs(d[q] - f[q]));
      off_float_grid += double(float(d[q])) != d[q];
    }
    INFO("peak " << peak << ", max |double - float| " << worst << ", " << off_float_grid << " of "
                 << d.size() << " double values not representable as float");
    REQUIRE(peak > 0);
    // The same run in two precisions: they agree to float round-off, but the
    // double file holds digits a float cannot.
    CHECK(worst < 1e-5 * peak);
    CHECK(worst > 0);
    CHECK(off_float_grid > d.size() / 4);
  }
  // The double run's velocity is the centred difference of its own stored
  // displacement, in double (recomputed here independently).
  const auto &u = v["double"]["/receivers/displacement"], &vel = v["double"]["/receivers/velocity"];
  const std::size_t nt = u.size() / 6;
  const double h = 0.0005;
  double peak = 0, worst = 0;
  for (std::size_t rc = 0; rc < 6; ++rc)
    for (std::size_t q = 0; q < nt; ++q) {
      const std::size_t lo = q == 0 ? 0 : q - 1, hi = std::min(nt - 1, q + 1);
      const double want = (u[rc * nt + hi] - u[rc * nt + lo]) / ((hi - lo) * h);
      peak = std::max(peak, std::abs(want));
      worst = std::max(worst, std::abs(vel[rc * nt + q] - want));
    }
  REQUIRE(peak > 0);
  CHECK(worst < 1e-12 * peak);
}
