// Checkpoints and restart: a run stopped at a checkpoint and continued gives
// the same output, bit for bit, as one that ran through; a checkpoint of
// another scene is refused.
#include "dlm/core/medium.hpp"
#include "dlm/io/checkpoint.hpp"
#include "dlm/run/run.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <sstream>

using namespace dlm;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string &name) {
  const fs::path d = fs::temp_directory_path() / ("dlm_test_checkpoint_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 24^3 points, isotropic, 150 steps of 2 ms, 3 receivers, one snapshot at step 75.
std::string small_scene(const fs::path &out, const std::string &extra = "") {
  return "[grid]\nspacing = 10.0\npoints = [24, 24, 24]\n"
         "[time]\nduration = 0.3\ndt = 0.002\n"
         "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1700.0\nrho = 2400.0\n"
         "[[source]]\ntype = \"force\"\nposition = [120.0, 120.0, 120.0]\n"
         "direction = [0.0, 0.0, 1.0]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 15.0\n"
         "[boundary]\nthickness = 6\n"
         "[[receiver]]\nname = \"xp\"\nposition = [160.0, 120.0, 120.0]\n"
         "[[receiver]]\nname = \"xm\"\nposition = [80.0, 120.0, 120.0]\n"
         "[[receiver]]\nname = \"yp\"\nposition = [120.0, 160.0, 120.0]\n"
         "[snapshots]\ntimes = [0.15]\nplanes = [\"xz\"]\nfields = [\"uz\", \"vz\"]\n"
         "[output]\nfolder = \"" +
         out.string() + "\"\nprefix = \"t\"\nenergy_every = 25\n" + extra;
}

std::vector<float> read_floats(const std::string &file, const std::string &ds) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t sp = H5Dget_space(d);
  std::vector<float> v(std::size_t(H5Sget_simple_extent_npoints(sp)));
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

void require_identical(const std::string &a, const std::string &b) {
  for (const char *ds : {"receivers/displacement", "receivers/velocity", "snapshots/xz/uz/000000",
                         "snapshots/xz/vz/000000"}) {
    INFO(ds);
    const auto va = read_floats(a, ds), vb = read_floats(b, ds);
    REQUIRE(va.size() == vb.size());
    REQUIRE(!va.empty());
    REQUIRE(std::memcmp(va.data(), vb.data(), va.size() * sizeof(float)) == 0);
  }
}

} // namespace

TEST_CASE("a run stopped at a checkpoint and restarted matches an uninterrupted run bit for bit",
          "[checkpoint]") {
  std::ostringstream log;
  const fs::path da = temp_dir("through"), db = temp_dir("stopped");
  const RunResult ra = run_scene(parse_scene(small_scene(da), "through"), log);
  REQUIRE(ra.steps == 150);

  const Scene sb = parse_scene(small_scene(db, "checkpoint_every = 60\n"), "stopped");
  const std::string ckpt = (db / "t.checkpoint.h5").string();
  try {
    run_scene(sb, log, "", 60);
    FAIL("the run was not interrupted");
  } catch (const Interrupted &e) {
    CHECK(e.status == 143);
    CHECK(e.step == 60);
    CHECK(e.checkpoint == ckpt);
    CHECK(std::string(e.what()) == "interrupted at step 60: checkpoint written to " + ckpt);
  }
  REQUIRE(fs::exists(ckpt));
  CHECK(!fs::exists(ckpt + ".partial"));
  CHECK(fs::exists(db / "t.h5.partial"));
  CHECK(!fs::exists(db / "t.h5"));
  CHECK(read_checkpoint(ckpt).step == 60);

  const RunResult rb = run_scene(sb, log, ckpt);
  REQUIRE(rb.steps == 150);
  require_identical(ra.output, rb.output);
}

// With a PML the layer's memory variables are part of the state: without
// them in the checkpoint the restarted run's layer would start from rest
// (the wave is in the layer by step 60) and differ.
TEST_CASE("a run with a PML restarted from a checkpoint matches an uninterrupted run bit for bit",
          "[checkpoint][pml]") {
  std::ostringstream log;
  const fs::path da = temp_dir("pml_through"), db = temp_dir("pml_stopped");
  auto scene = [](const fs::path &out, const std::string &extra) {
    std::string s = small_scene(out, extra);
    const std::string from = "[boundary]\nthickness = 6\n";
    s.replace(s.find(from), from.size(), "[boundary]\nthickness = 6\nabsorber = \"pml\"\n");
    return s;
  };
  const RunResult ra = run_scene(parse_scene(scene(da, ""), "through"), log);
  REQUIRE(ra.steps == 150);
  CHECK(log.str().find("absorbing layers: PML, 6 sites") != std::string::npos);
  const Scene sb = parse_scene(scene(db, "checkpoint_every = 60\n"), "stopped");
  const std::string ckpt = (db / "t.checkpoint.h5").string();
  CHECK_THROWS_AS(run_scene(sb, log, "", 60), Interrupted);
  REQUIRE(!read_checkpoint(ckpt).absorber.empty());
  const RunResult rb = run_scene(sb, log, ckpt);
  REQUIRE(rb.steps == 150);
  require_identical(ra.output, rb.output);
  // A checkpoint with a PML's memory does not continue a run with the sponge.
  const Scene sc = parse_scene(small_scene(db), "sponge");
  REQUIRE_THROWS_WITH(run_scene(sc, log, ckpt), Catch::Contains("restart: checkpoint"));
}

TEST_CASE("a restart after a snapshot re-emits the snapshots taken before the checkpoint",
          "[checkpoint]") {
  std::ostringstream log;
  const fs::path da = temp_dir("through2"), db = temp_dir("every40"), dc = temp_dir("resumed");
  const RunResult ra = run_scene(parse_scene(small_scene(da), "through2"), log);
  // Checkpoints at 40, 80, 120: the last one follows the snapshot at step 75.
  const RunResult rb =
      run_scene(parse_scene(small_scene(db, "checkpoint_every = 40\n"), "every40"), log);
  const std::string ckpt = (db / "t.checkpoint.h5").string();
  const Checkpoint c = read_checkpoint(ckpt);
  CHECK(c.step == 120);
  CHECK(c.snap_index == 1);
  CHECK(c.snapshots.size() == 2);
  require_identical(ra.output, rb.output);
  const RunResult rc = run_scene(parse_scene(small_scene(dc), "resumed"), log, ckpt);
  require_identical(ra.output, rc.output);
}

TEST_CASE("a restart from a checkpoint of another scene is refused", "[checkpoint]") {
  std::ostringstream log;
  const fs::path d = temp_dir("refuse");
  const std::string ckpt = (d / "t.checkpoint.h5").string();
  REQUIRE_THROWS_AS(run_scene(parse_scene(small_scene(d), "refuse"), log, "", 30), Interrupted);
  REQUIRE(fs::exists(ckpt));
  const Scene other = parse_scene(small_scene(d), "refuse", {"grid.spacing=12.0"});
  REQUIRE_THROWS_AS(run_scene(other, log, ckpt), InputError);
  REQUIRE_THROWS_WITH(run_scene(other, log, ckpt),
                      Catch::Contains("restart: checkpoint '" + ckpt + "'") &&
                          Catch::Contains("different scene") && Catch::Contains("spacing"));
  const std::string missing = (d / "missing.h5").string();
  REQUIRE_THROWS_AS(run_scene(parse_scene(small_scene(d), "refuse"), log, missing), InputError);
  REQUIRE_THROWS_WITH(run_scene(parse_scene(small_scene(d), "refuse"), log, missing),
                      Catch::Contains(missing));
}

TEST_CASE("checkpoint keys are validated", "[checkpoint]") {
  const fs::path d = temp_dir("keys");
  const Scene s =
      parse_scene(small_scene(d, "checkpoint_every = 7\ncheckpoint_minutes = 0.5\n"), "keys");
  CHECK(s.output.checkpoint_every == 7);
  CHECK(s.output.checkpoint_minutes == 0.5);
  const Scene def = parse_scene(small_scene(d), "keys");
  CHECK(def.output.checkpoint_every == 0);
  CHECK(def.output.checkpoint_minutes == 0.0);
  REQUIRE_THROWS_WITH(parse_scene(small_scene(d, "checkpoint_every = -1\n"), "keys"),
                      Catch::Contains("output.checkpoint_every: -1") &&
                          Catch::Contains("allowed: an integer >= 0"));
  REQUIRE_THROWS_WITH(parse_scene(small_scene(d, "checkpoint_minutes = -2.0\n"), "keys"),
                      Catch::Contains("output.checkpoint_minutes: -2") &&
                          Catch::Contains("allowed: a number >= 0"));
}
