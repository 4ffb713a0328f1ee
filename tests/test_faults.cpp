// Faults that explain themselves (docs/scenes.md, "Bad input: what dlm
// refuses"): source amplitudes the arithmetic cannot hold and the output size
// estimate against the files a run writes (the blow-up message of an
// overflow: test_engine.cpp).
#include "dlm/core/medium.hpp"
#include "dlm/run/run.hpp"

#include <catch2/catch.hpp>

#include <cfloat>
#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>

using namespace dlm;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string &name) {
  const fs::path d = fs::temp_directory_path() / ("dlm_test_faults_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 40^3 points at 10 m, vs 1700 m/s, rho 2400 kg/m^3: mu = 6.936e9 Pa.
std::string scene_text(const fs::path &out, const std::string &extra = "") {
  return "[grid]\nspacing = 10.0\npoints = [40, 40, 40]\n"
         "[time]\nduration = 0.08\n"
         "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1700.0\nrho = 2400.0\n"
         "[[source]]\ntype = \"force\"\nposition = [200.0, 200.0, 200.0]\n"
         "direction = [0.0, 0.0, 1.0]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 15.0\n"
         "[boundary]\nthickness = 8\n"
         "[[receiver]]\nname = \"xp\"\nposition = [260.0, 200.0, 200.0]\n"
         "[[receiver]]\nname = \"yp\"\nposition = [200.0, 260.0, 200.0]\n"
         "[snapshots]\ntimes = [0.02, 0.04]\nplanes = [\"xz\", \"xy\"]\nfields = [\"uz\", \"vz\"]\n"
         "[output]\nfolder = \"" +
         out.string() + "\"\nprefix = \"t\"\n" + extra;
}

std::string refusal(const Scene &s) {
  std::ostringstream log;
  try {
    run_scene(s, log);
  } catch (const InputError &e) {
    return e.what();
  }
  return "";
}

double number_after(const std::string &text, const std::string &before) {
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex(before + "([-+.0-9e]+)")));
  return std::stod(m[1]);
}

} // namespace

TEST_CASE("a source amplitude that overflows float is refused before stepping", "[run][faults]") {
  const fs::path out = temp_dir("overflow");
  const std::string msg =
      refusal(parse_scene(scene_text(out), "big", {"source[0].amplitude=1e33"}));
  INFO(msg);
  CHECK_THAT(msg, Catch::StartsWith("source[0].amplitude: 1e+33 N gives a near-source "
                                    "displacement of about "));
  CHECK_THAT(msg, Catch::Contains("in float the energy's products") &&
                      Catch::Contains("remedy: lattice.precision = \"double\" or a smaller "
                                      "amplitude"));
  CHECK(!fs::exists(out / "t.h5.partial")); // refused before the output exists
  // The numbers, against the medium's own: u = F / (4 pi mu a), mu = rho vs^2.
  const double mu = 2400.0 * 1700.0 * 1700.0, a = 10.0;
  CHECK(number_after(msg, "mu = ") == Approx(mu).epsilon(5e-3)); // 3 digits printed
  CHECK(number_after(msg, "displacement of about ") ==
        Approx(1e33 / (4 * M_PI * mu * a)).epsilon(5e-3));
  // The largest allowed: a quarter of the overflowing |u|, as a force.
  const double over = number_after(msg, "overflow above \\|u\\| = ");
  const double allowed = number_after(msg, "allowed: \\|amplitude\\| <= ");
  CHECK(allowed == Approx(over / 4 * 4 * M_PI * mu * a).epsilon(5e-3));
  // over = sqrt(FLT_MAX) / (2 / dt_max), dt_max within a factor 2 of the
  // Courant limit a / vp (1.069 a / vp for this medium, `dlm medium`).
  CHECK(over > std::sqrt(double(FLT_MAX)) * 0.5 * (a / 3000.0) / 2);
  CHECK(over < std::sqrt(double(FLT_MAX)) * 2 * (a / 3000.0) / 2);

  // Just below the limit the run goes through, with finite traces.
  std::ostringstream log;
  const std::string below = std::to_string(0.9 * allowed);
  REQUIRE_NOTHROW(
      run_scene(parse_scene(scene_text(out), "below", {"source[0].amplitude=" + below}), log));
  CHECK(fs::exists(out / "t.h5"));
  // Just above it, refused.
  CHECK_THAT(refusal(parse_scene(scene_text(out), "above",
                                 {"source[0].amplitude=" + std::to_string(1.1 * allowed)})),
             Catch::StartsWith("source[0].amplitude: "));
  // In double the same amplitude is far inside the range.
  REQUIRE_NOTHROW(
      run_scene(parse_scene(scene_text(out), "double",
                            {"source[0].amplitude=1e33", "lattice.precision=\"double\""}),
                log));
}

TEST_CASE("a moment tensor's amplitude is checked too, and several sources add up",
          "[run][faults]") {
  const fs::path out = temp_dir("moment");
  // |M| = sqrt(2) for Mxy = 1: u = amplitude sqrt(2) / (4 pi mu a^2). Each
  // source alone within the limit (8.2e15 m here), both together beyond it.
  const std::string moment = "[[source]]\ntype = \"moment\"\nposition = [200.0, 200.0, 200.0]\n"
                             "moment = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]\namplitude = 4.0e28\n"
                             "f0 = 15.0\n";
  const Scene s =
      parse_scene(scene_text(out, "") + "\n" + moment, "m", {"source[0].amplitude=5e27"});
  const std::string msg = refusal(s);
  INFO(msg);
  CHECK_THAT(msg, Catch::StartsWith("source[1].amplitude: 4e+28 N m gives") &&
                      Catch::Contains("|M| / (4 pi mu a^2)") &&
                      Catch::Contains("with the other sources scaled alike"));
  const double mu = 2400.0 * 1700.0 * 1700.0, a = 10.0;
  const double u_moment = 4e28 * std::sqrt(2.0) / (4 * M_PI * mu * a * a),
               u_force = 5e27 / (4 * M_PI * mu * a);
  CHECK(number_after(msg, "displacement of about ") == Approx(u_moment).epsilon(5e-3));
  CHECK(number_after(msg, "m \\(") == Approx(u_moment + u_force).epsilon(5e-3));
}

TEST_CASE("the output estimate covers the files a run writes", "[run][faults]") {
  for (const std::string precision : {"float", "double"}) {
    const fs::path out = temp_dir("estimate_" + precision);
    const Scene s = parse_scene(
        scene_text(out, "segy = true\ncheckpoint_every = 40\n"), "e",
        {"time.dt=0.001", "snapshots.volume=true", "lattice.precision=\"" + precision + "\""});
    std::ostringstream log;
    run_scene(s, log);
    const OutputEstimate e = estimate_output_bytes(s, 0.001);
    INFO(precision << ": estimate h5 " << e.hdf5() << ", segy " << e.segy << ", checkpoint "
                   << e.checkpoint);
    const double h5 = double(fs::file_size(out / "t.h5")),
                 segy =
                     double(fs::file_size(out / "t.sgy") + fs::file_size(out / "t_velocity.sgy")),
                 ckpt = double(fs::file_size(out / "t.checkpoint.h5"));
    INFO("written: h5 " << h5 << ", segy " << segy << ", checkpoint " << ckpt);
    // At least what is written, and not much more.
    CHECK(e.hdf5() >= h5);
    CHECK(e.hdf5() <= 1.3 * h5 + 65536);
    CHECK(e.segy == segy); // fixed-size headers and traces: exact
    CHECK(e.checkpoint >= ckpt);
    CHECK(e.checkpoint <= 1.3 * ckpt + 65536);
    CHECK(e.total() == Approx(e.hdf5() + e.segy + 2 * e.checkpoint + e.reserve));
    CHECK(!fs::exists(out / "t.h5.reserve")); // deleted with the file closed
  }
}
