// Scene parsing: a full valid scene, the --set overrides, the example scenes
// in inputs/, and one message per class of bad input.
#include "dlm/scene/scene.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

using namespace dlm;
using Catch::Contains;
namespace fs = std::filesystem;

namespace {

// A minimal valid scene; the bad-input cases append to or edit it.
const std::string kBase = R"(
[grid]
spacing = 5.0
points = [40, 40, 40]
[time]
duration = 0.1
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1730.0
rho = 2400.0
[[source]]
position = [100.0, 100.0, 100.0]
f0 = 20.0
[boundary]
thickness = 5
)";

Scene parse(const std::string &text, const std::vector<std::string> &set = {}) {
  return parse_scene(text, "test.toml", set);
}

// Replaces the first occurrence of `from` in kBase.
std::string edit(const std::string &from, const std::string &to) {
  std::string s = kBase;
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / "dlm_test_scene";
  fs::create_directories(d);
  return d;
}

void write(const fs::path &p, const std::string &text) {
  std::ofstream out(p);
  out << text;
}

} // namespace

TEST_CASE("a full scene parses to the expected values", "[scene]") {
  const fs::path dir = temp_dir();
  write(dir / "w.txt", "# t value\n0.0 0.0\n0.001 1.0\n0.002 0.5\n");
  const std::string text = R"(
[grid]
spacing = 5
extent = [1000.0, 800.0, 600.0]
origin = [10.0, 0.0, 0.0]
periodic = [false, true, false]
[time]
duration = 0.3
dt = 2e-4
[[medium]]
name = "background"
type = "isotropic"
vp = 3000.0
vs = 1730.0
rho = 2400.0
[[medium]]
region = "layer"
z_top = 200.0
z_bottom = 600.0
type = "vti"
vp0 = 3000.0
vs0 = 1500.0
rho = 2200.0
epsilon = 0.2
delta = 0.1
gamma = 0.15
tilt = 30.0
[[medium]]
region = "box"
min = [0.0, 0.0, 0.0]
max = [100.0, 100.0, 100.0]
type = "igel1995"
vp = 3000.0
rho = 2000.0
order = "paper"
[lattice]
precision = "double"
[[source]]
type = "force"
position = [500.0, 400.0, 300.0]
direction = [0.0, 3.0, 4.0]
amplitude = 1.0e9
f0 = 20.0
[[source]]
type = "moment"
position = [510.0, 400.0, 300.0]
moment = [1, 1, 1, 0, 0, 0]
wavelet = "file"
file = ")" + (dir / "w.txt").string() +
                           R"("
[boundary]
free_surface = true
thickness = 10
strength = 2.5
[[receiver]]
name = "a"
position = [500.0, 400.0, 0.0]
[[receiver_line]]
name = "line"
from = [100.0, 400.0, 0.0]
to = [900.0, 400.0, 0.0]
count = 5
[[receiver_grid]]
name = "g"
origin = [100.0, 100.0, 50.0]
step_a = [10.0, 0.0, 0.0]
step_b = [0.0, 10.0, 0.0]
count = [2, 3]
[snapshots]
times = [0.0, 0.16, 0.3]
planes = ["xy"]
fields = ["uz", "vz"]
[output]
folder = "out"
receiver_every = 2
)";
  const Scene s = parse(text);
  CHECK(s.path == "test.toml");
  CHECK(s.grid.spacing == 5.0);
  // ceil(1000/5)+1 = 201 -> 202; 161 -> 162; 121 -> 122
  CHECK(s.grid.points == std::array<int, 3>{202, 162, 122});
  CHECK(s.grid.extent(0) == Approx(1005.0));
  CHECK(s.grid.origin[0] == 10.0);
  CHECK(s.grid.periodic == std::array<bool, 3>{false, true, false});
  CHECK(s.time.duration == 0.3);
  REQUIRE(s.time.dt);
  CHECK(*s.time.dt == 2e-4);
  CHECK_FALSE(s.time.dt_fraction); // planned (plan_time_step)

  REQUIRE(s.regions.size() == 3);
  CHECK(s.regions[0].name == "background");
  CHECK(s.regions[0].shape == RegionSpec::Shape::Everywhere);
  CHECK(s.regions[0].medium.C(2, 2) == Approx(2400.0 * 3000.0 * 3000.0));
  CHECK(s.regions[1].shape == RegionSpec::Shape::Layer);
  CHECK(s.regions[1].z_top == 200.0);
  CHECK(s.regions[1].z_bottom == 600.0);
  const Medium vti = vti_thomsen(3000, 1500, 2200, 0.2, 0.1, 0.15, 30.0, 0.0);
  CHECK((s.regions[1].medium.C - vti.C).norm() < 1e-9 * vti.C.norm());
  CHECK(s.regions[1].medium.rho == 2200.0);
  CHECK(s.regions[2].shape == RegionSpec::Shape::Box);
  CHECK(s.regions[2].max[1] == 100.0);
  const Medium ig = igel1995(3000, 2000, VoigtOrder::Paper);
  CHECK((s.regions[2].medium.C - ig.C).norm() < 1e-9 * ig.C.norm());
  CHECK_FALSE(s.model);
  CHECK(s.representation == "auto");
  CHECK(s.precision == "double");

  REQUIRE(s.sources.size() == 2);
  CHECK(s.sources[0].kind == SourceSpec::Kind::PointForce);
  CHECK(s.sources[0].direction[1] == Approx(0.6));
  CHECK(s.sources[0].direction[2] == Approx(0.8));
  CHECK(s.sources[0].amplitude == 1e9);
  CHECK(s.sources[0].f0 == 20.0);
  CHECK_FALSE(s.sources[0].t0);
  CHECK(s.sources[1].kind == SourceSpec::Kind::MomentTensor);
  CHECK(s.sources[1].moment == std::array<double, 6>{1, 1, 1, 0, 0, 0});
  CHECK(s.sources[1].wavelet == SourceSpec::Wavelet::File);
  CHECK(s.sources[1].file_t == std::vector<double>{0.0, 0.001, 0.002});
  CHECK(s.sources[1].file_v == std::vector<double>{0.0, 1.0, 0.5});

  CHECK(s.free_surface);
  // y is periodic and z- is the free surface: neither absorbs.
  CHECK(s.absorbing.faces == std::array<bool, 6>{true, true, false, false, false, true});
  CHECK(s.absorbing.thickness == 10);
  CHECK(s.absorbing.strength == 2.5);

  REQUIRE(s.receivers.size() == 1 + 5 + 6);
  CHECK(s.receivers[0].name == "a");
  CHECK(s.receivers[1].name == "line_000");
  CHECK(s.receivers[5].name == "line_004");
  CHECK(s.receivers[3].position[0] == Approx(500.0));
  CHECK(s.receivers[5].position[0] == Approx(900.0));
  CHECK(s.receivers[6].name == "g_000_000");
  CHECK(s.receivers[11].name == "g_001_002");
  CHECK(s.receivers[11].position == std::array<double, 3>{110.0, 120.0, 50.0});

  CHECK(s.snapshots.times == std::vector<double>{0.0, 0.16, 0.3});
  CHECK(s.snapshots.planes == std::vector<std::string>{"xy"});
  CHECK(s.snapshots.through == std::array<double, 3>{500.0, 400.0, 300.0});
  CHECK_FALSE(s.snapshots.volume);
  CHECK(s.snapshots.fields == std::vector<std::string>{"uz", "vz"});
  CHECK(s.output.folder == "out");
  CHECK(s.output.prefix == "test"); // the scene file's stem
  CHECK(s.output.velocity);
  CHECK(s.output.receiver_every == 2);
  CHECK(s.output.energy_every == 100);
}

TEST_CASE("defaults of the minimal scene", "[scene]") {
  const Scene s = parse(kBase);
  CHECK(s.absorbing.faces == std::array<bool, 6>{true, true, true, true, true, true});
  CHECK_FALSE(s.free_surface);
  CHECK_FALSE(s.time.dt);
  CHECK(s.sources[0].direction == std::array<double, 3>{0, 0, 1});
  CHECK(s.snapshots.times.empty());
  CHECK(s.receivers.empty());
  CHECK(s.output.prefix == "test");
  // Free surface alone drops z- from the default absorbing faces.
  const Scene fs = parse(kBase + "free_surface = true\n");
  CHECK(fs.absorbing.faces == std::array<bool, 6>{true, true, true, true, false, true});
}

TEST_CASE("overrides from --set replace and add values before validation", "[scene]") {
  const Scene s =
      parse(kBase, {"time.duration=0.05", "grid.spacing=10", "source.0.f0=15", "source[0].t0 = 0.1",
                    "output.folder=\"x y\"", "output.prefix=bare", "grid.points=[20, 30, 40]",
                    "medium[0].vs=1500", "snapshots.times=[0.01]"});
  CHECK(s.time.duration == 0.05);
  CHECK(s.grid.spacing == 10.0);
  CHECK(s.grid.points == std::array<int, 3>{20, 30, 40});
  CHECK(s.sources[0].f0 == 15.0);
  REQUIRE(s.sources[0].t0);
  CHECK(*s.sources[0].t0 == 0.1);
  CHECK(s.output.folder == "x y");
  CHECK(s.output.prefix == "bare");
  CHECK(s.regions[0].medium.C(3, 3) == Approx(2400.0 * 1500.0 * 1500.0));
  CHECK(s.snapshots.times == std::vector<double>{0.01});
  // A single element of an inline array.
  CHECK(parse(kBase, {"source.0.position.2=150"}).sources[0].position[2] == 150.0);
}

TEST_CASE("bad --set overrides name the key and the override", "[scene]") {
  REQUIRE_THROWS_WITH(parse(kBase, {"time.durration=0.1"}),
                      Contains("time.durration: unknown key; did you mean time.duration?") &&
                          Contains("--set 'time.durration=0.1'"));
  REQUIRE_THROWS_WITH(parse(kBase, {"source.0.f00=15"}),
                      Contains("source[0].f00") && Contains("did you mean source[0].f0?"));
  REQUIRE_THROWS_WITH(parse(kBase, {"sorce.0.f0=15"}),
                      Contains("sorce: unknown key; did you mean source?"));
  REQUIRE_THROWS_WITH(parse(kBase, {"time.duration"}), Contains("--set 'time.duration'"));
  REQUIRE_THROWS_WITH(parse(kBase, {"source.3.f0=15"}),
                      Contains("source[3]") && Contains("1 elements"));
  REQUIRE_THROWS_WITH(parse(kBase, {"time.duration=-1"}),
                      Contains("time.duration: -1 s") && Contains("--set"));
}

TEST_CASE("malformed TOML gives the line and column", "[scene]") {
  REQUIRE_THROWS_WITH(parse("[grid]\nspacing = = 5\n"),
                      Contains("test.toml:2:") && Contains("malformed TOML") && Contains("line 2"));
}

TEST_CASE("unknown keys suggest the nearest valid key", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("spacing = 5.0", "spacng = 5.0")),
                      Contains("grid.spacng: unknown key; did you mean grid.spacing?"));
  REQUIRE_THROWS_WITH(parse(edit("[grid]", "[gird]")),
                      Contains("gird: unknown key; did you mean grid?"));
  REQUIRE_THROWS_WITH(parse(edit("vs = 1730.0", "vs0 = 1730.0")),
                      Contains("medium[0].vs0: not used with") && Contains("type = \"isotropic\""));
  REQUIRE_THROWS_WITH(parse(edit("vs = 1730.0", "vss = 1730.0")),
                      Contains("medium[0].vss: unknown key; did you mean medium[0].vs?"));
  REQUIRE_THROWS_WITH(parse(kBase + "zzzzzzzz = 1\n"),
                      Contains("boundary.zzzzzzzz: unknown key; allowed keys: free_surface"));
}

TEST_CASE("missing required keys", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("spacing = 5.0", "")), Contains("grid.spacing: missing"));
  REQUIRE_THROWS_WITH(parse(edit("duration = 0.1", "")), Contains("time.duration: missing"));
  REQUIRE_THROWS_WITH(parse(edit("position = [100.0, 100.0, 100.0]", "")),
                      Contains("source[0].position: missing"));
  REQUIRE_THROWS_WITH(parse(edit("points = [40, 40, 40]", "")),
                      Contains("grid.extent: missing") && Contains("grid.points"));
}

TEST_CASE("wrong types", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("spacing = 5.0", "spacing = \"five\"")),
                      Contains("grid.spacing: \"five\" is a string; allowed: a number"));
  REQUIRE_THROWS_WITH(parse(edit("points = [40, 40, 40]", "points = [40, 40.5, 40]")),
                      Contains("grid.points: [40, 40.5, 40]") && Contains("3 integers"));
  REQUIRE_THROWS_WITH(parse(edit("[[source]]", "[source]")),
                      Contains("source: is a single table") && Contains("[[source]]"));
}

TEST_CASE("non-positive or non-finite spacing, dt and duration", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("spacing = 5.0", "spacing = 0.0")),
                      Contains("grid.spacing: 0 m; allowed: finite and > 0"));
  REQUIRE_THROWS_WITH(parse(edit("spacing = 5.0", "spacing = inf")),
                      Contains("grid.spacing: inf m"));
  REQUIRE_THROWS_WITH(parse(edit("duration = 0.1", "duration = -0.1")),
                      Contains("time.duration: -0.1 s; allowed: finite and > 0"));
  REQUIRE_THROWS_WITH(parse(edit("duration = 0.1", "duration = 0.1\ndt = nan")),
                      Contains("time.dt: nan s"));
  REQUIRE_THROWS_WITH(parse(edit("duration = 0.1", "duration = 0.1\ndt_fraction = 1.5")),
                      Contains("time.dt_fraction: 1.5; allowed: in (0, 1]"));
  REQUIRE_THROWS_WITH(parse(edit("points = [40, 40, 40]", "points = [40, 41, 40]")),
                      Contains("grid.points: [40, 41, 40]") && Contains("even"));
}

TEST_CASE("medium errors carry the key path", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("vs = 1730.0", "vs = 3500.0")), Contains("medium[0]: vs: 3500"));
  REQUIRE_THROWS_WITH(parse(edit("type = \"isotropic\"", "type = \"isotropc\"")),
                      Contains("medium[0].type: \"isotropc\" is not allowed") &&
                          Contains("\"isotropic\", \"vti\", \"igel1995\", \"voigt\""));
  const std::string voigt = R"(
[[medium]]
type = "voigt"
rho = 2000.0
C = [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0],
     [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, -1]]
unit = "GPa"
)";
  REQUIRE_THROWS_WITH(parse(kBase + voigt), Contains("medium[1]: C is not positive definite"));
  REQUIRE_THROWS_WITH(parse(kBase + "[[medium]]\nregion = \"box\"\n"
                                    "min = [0, 0, 0]\nmax = [0, 10, 10]\n"
                                    "type = \"isotropic\"\nvp = 3000\nvs = 1000\n"
                                    "rho = 2000\n"),
                      Contains("medium[1].min: [0, 0, 0]") && Contains("min < max"));
  // A box alone leaves most of the grid without a medium.
  REQUIRE_THROWS_WITH(
      parse(edit("type = \"isotropic\"", "region = \"box\"\nmin = [0, 0, 0]\nmax = [50, 50, 50]\n"
                                         "type = \"isotropic\"")),
      Contains("medium: the regions leave part of the grid without a medium"));
}

TEST_CASE("a valid voigt medium in GPa", "[scene]") {
  const std::string voigt = R"(
[[medium]]
type = "voigt"
rho = 2000.0
C = [[20, 5, 5, 0, 0, 0], [5, 20, 5, 0, 0, 0], [5, 5, 20, 0, 0, 0],
     [0, 0, 0, 7, 0, 0], [0, 0, 0, 0, 7, 0], [0, 0, 0, 0, 0, 7]]
unit = "GPa"
)";
  const Scene s = parse(kBase + voigt);
  REQUIRE(s.regions.size() == 2);
  CHECK(s.regions[1].medium.C(0, 0) == Approx(20e9));
  CHECK(s.regions[1].medium.C(3, 3) == Approx(7e9));
}

TEST_CASE("at least one medium or model and one source", "[scene]") {
  const std::string nomedium = R"(
[grid]
spacing = 5.0
points = [40, 40, 40]
[time]
duration = 0.1
[[source]]
position = [100.0, 100.0, 100.0]
f0 = 20.0
[boundary]
thickness = 5
)";
  REQUIRE_THROWS_WITH(parse(nomedium), Contains("medium: missing") && Contains("[model]"));
  std::string nosource = kBase;
  nosource.erase(nosource.find("[[source]]"),
                 nosource.find("[boundary]") - nosource.find("[[source]]"));
  REQUIRE_THROWS_WITH(parse(nosource), Contains("source: missing"));
}

TEST_CASE("sources and receivers outside the grid or in an absorbing layer", "[scene]") {
  // points 40 at a = 5: x in [0, 195]; 5 layer sites = 25 m.
  REQUIRE_THROWS_WITH(parse(edit("[100.0, 100.0, 100.0]", "[1200.0, 0.0, 0.0]")),
                      Contains("source[0].position: [1200, 0, 0] m is outside the grid") &&
                          Contains("x in [0, 195]"));
  REQUIRE_THROWS_WITH(parse(edit("[100.0, 100.0, 100.0]", "[10.0, 100.0, 100.0]")),
                      Contains("source[0].position: [10, 100, 100] m is inside the absorbing "
                               "layer on face x-") &&
                          Contains("x in [25, 170]"));
  REQUIRE_THROWS_WITH(parse(kBase + "[[receiver]]\nname = \"r\"\nposition = [0.0, 0.0, -1.0]\n"),
                      Contains("receiver[0].position: [0, 0, -1] m is outside the grid"));
  REQUIRE_THROWS_WITH(
      parse(kBase + "[[receiver_line]]\nfrom = [50.0, 50.0, 50.0]\nto = [300.0, 50.0, 50.0]\n"
                    "count = 3\n"),
      Contains("receiver_line[0].to: [300, 50, 50] m is outside the grid"));
  REQUIRE_THROWS_WITH(
      parse(kBase + "[[receiver_line]]\nfrom = [50.0, 50.0, 50.0]\nto = [100.0, 50.0, 50.0]\n"
                    "count = 1\n"),
      Contains("receiver_line[0].count: 1; allowed"));
  REQUIRE_THROWS_WITH(parse(kBase + "[[receiver]]\nname = \"a\"\nposition = [50.0, 50.0, 50.0]\n"
                                    "[[receiver]]\nname = \"a\"\nposition = [55.0, 50.0, 50.0]\n"),
                      Contains("\"a\" is used twice"));
}

TEST_CASE("a receiver inside an absorbing layer is refused", "[scene]") {
  REQUIRE_THROWS_WITH(
      parse(kBase + "[[receiver]]\nname = \"edge\"\nposition = [5.0, 100.0, 100.0]\n"),
      Contains("receiver[0].position: [5, 100, 100] m is inside the absorbing "
               "layer"));
}

TEST_CASE("absorbing layers thicker than the grid", "[scene]") {
  REQUIRE_THROWS_WITH(parse(edit("thickness = 5", "thickness = 20")),
                      Contains("boundary.thickness: 20 sites; allowed: at most 19"));
  REQUIRE_THROWS_WITH(parse(edit("thickness = 5", "thickness = 5\nabsorbing = [\"x-\", \"q\"]")),
                      Contains("boundary.absorbing: \"q\" is not allowed") &&
                          Contains("\"x-\", \"x+\""));
  REQUIRE_THROWS_WITH(
      parse(edit("thickness = 5",
                 "thickness = 5\nfree_surface = true\nabsorbing = [\"z-\", \"z+\"]")),
      Contains("boundary.absorbing: \"z-\" with boundary.free_surface = true"));
}

// Without boundary.absorber, thickness or strength, over one isotropic
// medium without a free surface: the PML over a quarter of the S wavelength
// at the lowest Ricker f0 (vs 1730 m/s, 20 Hz: 43.25 m), half of it where
// accuracy.target < 0.02, in sites of the spacing, 12 to 30 of them;
// anything else keeps the 30-site sponge.
TEST_CASE("dlm sizes the default layers in wavelengths", "[scene]") {
  // 80 points at spacing h (400 m at 5 m), the source in the middle.
  auto scene = [](double h, const std::string &medium, double f0, const std::string &boundary) {
    return "[grid]\nspacing = " + std::to_string(h) + "\npoints = [80, 80, 80]\n[time]\n" +
           "duration = 0.1\n[[medium]]\n" + medium + "[[source]]\nposition = [" +
           std::to_string(40 * h) + ", " + std::to_string(40 * h) + ", " + std::to_string(40 * h) +
           "]\nf0 = " + std::to_string(f0) + "\n" + boundary;
  };
  const std::string iso = "type = \"isotropic\"\nvp = 3000.0\nvs = 1730.0\nrho = 2400.0\n";
  auto sized = [&](double h, const std::string &medium, double f0, const std::string &boundary) {
    const Scene s = parse(scene(h, medium, f0, boundary));
    return std::make_pair(s.absorbing.absorber, s.absorbing.sized ? s.absorbing.thickness : -1);
  };
  CHECK(sized(5, iso, 20, "") == std::make_pair(Absorber::Pml, 12));   // 2.2 sites: 12
  CHECK(sized(2.5, iso, 20, "") == std::make_pair(Absorber::Pml, 12)); // 4.3 sites: 12
  CHECK(sized(2.5, iso, 10, "") == std::make_pair(Absorber::Pml, 18)); // 17.3 sites
  CHECK(sized(2.5, iso, 10, "[boundary]\nabsorbing = [\"x-\"]\n") ==
        std::make_pair(Absorber::Pml, 18));
  CHECK(sized(5, iso, 2, "") == std::make_pair(Absorber::Pml, 30)); // 43 sites, capped
  // A tighter accuracy.target: half the wavelength.
  CHECK(sized(5, iso, 10, "") == std::make_pair(Absorber::Pml, 12)); // 8.65 sites: 12
  CHECK(sized(5, iso, 10, "[accuracy]\ntarget = 0.01\n") ==
        std::make_pair(Absorber::Pml, 18)); // 17.3 sites
  // The scene's own choice: a thickness alone or a strength is the sponge's.
  CHECK(sized(2.5, iso, 20, "[boundary]\nthickness = 5\n") ==
        std::make_pair(Absorber::Sponge, -1));
  CHECK(sized(2.5, iso, 20, "[boundary]\nstrength = 20.0\n") ==
        std::make_pair(Absorber::Sponge, -1));
  // Where the octahedral form cannot run: the 30-site sponge.
  CHECK(sized(2.5, iso, 20, "[boundary]\nfree_surface = true\n") ==
        std::make_pair(Absorber::Sponge, -1));
  const Scene igel = parse(scene(
      2.5, "type = \"igel1995\"\nvp = 3000.0\nrho = 2400.0\norder = \"paper\"\n", 20, ""));
  CHECK(igel.absorbing.absorber == Absorber::Sponge);
  CHECK(igel.absorbing.thickness == kDefaultAbsorbingThickness);
}

TEST_CASE("boundary.absorber picks the layers and their defaults", "[scene]") {
  CHECK(parse(kBase).absorbing.absorber == Absorber::Sponge); // a thickness alone: the sponge
  const Scene pml = parse(edit("thickness = 5", "absorber = \"pml\""));
  CHECK(pml.absorbing.absorber == Absorber::Pml);
  CHECK(pml.absorbing.thickness == kDefaultPmlThickness);
  CHECK(pml.absorbing.reflection == kDefaultPmlReflection);
  CHECK(AbsorbingSpec{}.thickness == kDefaultAbsorbingThickness);
  CHECK(parse(edit("thickness = 5", "absorber = \"pml\"\nthickness = 8\nreflection = 1e-4"))
            .absorbing.reflection == 1e-4);
  REQUIRE_THROWS_WITH(parse(edit("thickness = 5", "absorber = \"cpml\"")),
                      Contains("boundary.absorber: \"cpml\" is not allowed") &&
                          Contains("\"pml\""));
  REQUIRE_THROWS_WITH(parse(edit("thickness = 5", "thickness = 5\nreflection = 0.01")),
                      Contains("boundary.reflection: with boundary.absorber = \"sponge\""));
  REQUIRE_THROWS_WITH(parse(edit("thickness = 5", "absorber = \"pml\"\nreflection = 0.5")),
                      Contains("boundary.reflection: 0.5; allowed: 0 < reflection <= 0.1"));
}

TEST_CASE("snapshot times outside [0, duration]", "[scene]") {
  REQUIRE_THROWS_WITH(parse(kBase + "[snapshots]\ntimes = [0.05, 0.5]\n"),
                      Contains("snapshots.times[1]: 0.5 s; allowed: in [0, 0.1]"));
  REQUIRE_THROWS_WITH(parse(kBase + "[snapshots]\ntimes = [0.05]\nplanes = [\"xx\"]\n"),
                      Contains("snapshots.planes: \"xx\" is not allowed") &&
                          Contains("\"xy\", \"xz\", \"yz\""));
}

TEST_CASE("unknown enum strings list the allowed values", "[scene]") {
  REQUIRE_THROWS_WITH(parse(kBase + "[lattice]\nprecision = \"half\"\n"),
                      Contains("lattice.precision: \"half\" is not allowed; allowed: "
                               "\"float\", \"double\""));
  REQUIRE_THROWS_WITH(parse(edit("f0 = 20.0", "f0 = 20.0\nwavelet = \"gabor\"")),
                      Contains("source[0].wavelet: \"gabor\"") && Contains("\"ricker\""));
  REQUIRE_THROWS_WITH(parse(edit("f0 = 20.0", "f0 = 20.0\ndirection = [0, 0, 0]")),
                      Contains("source[0].direction: [0, 0, 0]; allowed: a non-zero vector"));
  REQUIRE_THROWS_WITH(parse(edit("f0 = 20.0", "f0 = -3.0")),
                      Contains("source[0].f0: -3 Hz; allowed: finite and > 0"));
}

TEST_CASE("wavelet and model files", "[scene]") {
  const fs::path dir = temp_dir();
  write(dir / "bad.txt", "0.0 0.0\n0.001 1.0\n0.001 0.5\n");
  const std::string wav =
      edit("f0 = 20.0", "wavelet = \"file\"\nfile = \"" + (dir / "bad.txt").string() + "\"");
  REQUIRE_THROWS_WITH(parse(wav), Contains("source[0].file") && Contains("line 3") &&
                                      Contains("strictly increasing"));
  const std::string missing =
      edit("f0 = 20.0", "wavelet = \"file\"\nfile = \"" + (dir / "nope.txt").string() + "\"");
  REQUIRE_THROWS_WITH(parse(missing), Contains("source[0].file") && Contains("nope.txt"));

  const std::string model =
      "[model]\nfile = \"" + (dir / "model.h5").string() + "\"\nmode = \"isotropic\"\n";
  fs::remove(dir / "model.h5");
  REQUIRE_THROWS_WITH(parse(kBase + model),
                      Contains("model.file") && Contains("model.h5") && Contains("not readable"));
  write(dir / "model.h5", "not really hdf5; the parser does not open it\n");
  const Scene s = parse(kBase + model);
  REQUIRE(s.model);
  CHECK(s.model->mode == "isotropic");
  CHECK(s.model->path == (dir / "model.h5").string());

  // A scene file: relative paths resolve against the scene's folder.
  write(dir / "ok.txt", "0 0\n0.001 1\n");
  write(dir / "scene.toml", edit("f0 = 20.0", "wavelet = \"file\"\nfile = \"ok.txt\""));
  const Scene f = load_scene((dir / "scene.toml").string());
  CHECK(f.sources[0].file_v == std::vector<double>{0.0, 1.0});
  CHECK(f.output.prefix == "scene");
}

TEST_CASE("generated model with a scaled base medium", "[scene]") {
  const std::string text = edit("[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1730.0\n"
                                "rho = 2400.0\n",
                                "[model]\ngenerate = \"thrust_fold\"\nvp_range = [2000.0, "
                                "5000.0]\nbase = { type = \"igel1995\", vp = 3000.0, rho = "
                                "2000.0, order = \"paper\" }\n");
  const Scene s = parse(text);
  REQUIRE(s.model);
  CHECK(s.model->generate == "thrust_fold");
  CHECK(s.model->mode == "scale");
  CHECK(s.model->vp_range == std::array<double, 2>{2000.0, 5000.0});
  CHECK(s.model->base.rho == 2000.0);
  CHECK(s.regions.empty());
  std::string bad = text;
  bad.replace(bad.find("vp = 3000.0, rho"), 2, "vq");
  REQUIRE_THROWS_WITH(parse(bad), Contains("model.base.vq: unknown key; did you mean "
                                           "model.base.vp?"));
}

TEST_CASE("the example scenes in inputs/ parse", "[scene]") {
#ifdef DLM_SOURCE_DIR
  const fs::path dir = fs::path(DLM_SOURCE_DIR) / "inputs";
#else
  // No DLM_SOURCE_DIR from the build: this file's own location.
  const fs::path dir = fs::path(__FILE__).parent_path().parent_path() / "inputs";
#endif
  if (!fs::exists(dir)) {
    WARN("no inputs/ folder at " << dir << "; skipped");
    return;
  }
  int count = 0;
  for (const auto &e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".toml")
      continue;
    INFO(e.path());
    Scene s;
    REQUIRE_NOTHROW(s = load_scene(e.path().string()));
    CHECK(!s.sources.empty());
    CHECK(!s.receivers.empty());
    ++count;
  }
  CHECK(count >= 2);
}
