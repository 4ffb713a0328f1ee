// The run's tasks (include/dlm/run/) and the gathers beneath them
// (io/gather.hpp), each against a reference of its own: the engine's field
// read directly, weights applied by hand, a whole array cut and put back,
// synthetic clocks and energies.
#include "dlm/core/medium.hpp"
#include "dlm/engine/engine.hpp"
#include "dlm/io/gather.hpp"
#include "dlm/medium/scene_medium.hpp"
#include "dlm/parallel/ranks.hpp"
#include "dlm/run/checkpoint_task.hpp"
#include "dlm/run/energy_check.hpp"
#include "dlm/run/engine_options.hpp"
#include "dlm/run/progress.hpp"
#include "dlm/run/rank_box.hpp"
#include "dlm/run/receivers.hpp"
#include "dlm/run/segy_traces.hpp"
#include "dlm/run/snapshots.hpp"
#include "dlm/run/sources.hpp"
#include "dlm/run/stop_signals.hpp"
#include "dlm/scene/scene.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace dlm;
namespace fs = std::filesystem;

namespace {

using Space = Kokkos::DefaultExecutionSpace;
using Eng = Engine<float, Space>;

fs::path temp_dir(const std::string &name) {
  const fs::path d = fs::temp_directory_path() / ("dlm_test_run_tasks_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 24^3 points, isotropic, 40 steps of 2 ms, two receivers between sites.
Scene small_scene(const fs::path &out, const std::string &extra = "") {
  return parse_scene(
      "[grid]\nspacing = 10.0\npoints = [24, 24, 24]\n"
      "[time]\nduration = 0.08\ndt = 0.002\n"
      "[[medium]]\ntype = \"isotropic\"\nvp = 3000.0\nvs = 1700.0\nrho = 2400.0\n"
      "[[source]]\ntype = \"force\"\nposition = [120.0, 120.0, 120.0]\n"
      "direction = [0.0, 0.6, 0.8]\namplitude = 1.0e9\nwavelet = \"ricker\"\nf0 = 25.0\n"
      "[boundary]\nthickness = 6\n"
      "[[receiver]]\nname = \"a\"\nposition = [143.0, 121.0, 126.0]\n"
      "[[receiver]]\nname = \"b\"\nposition = [104.0, 137.5, 112.0]\n"
      "[snapshots]\ntimes = [0.04]\nplanes = [\"xz\"]\nthrough = [120.0, 130.0, 120.0]\n"
      "fields = [\"uz\", \"vz\"]\n"
      "[output]\nfolder = \"" +
          out.string() + "\"\nprefix = \"t\"\n" + extra,
      "test_run_tasks");
}

constexpr double kDt = 0.002;

// A scene's engine on one rank, with its sources.
struct Run {
  Scene scene;
  SceneMedium sm;
  EngineOptions opt;
  Eng eng;
  RankBox box;
  Sources sources;
  long nsteps;
  explicit Run(Scene s)
      : scene(std::move(s)), sm(build_scene_medium(scene)),
        opt(scene_engine_options(scene, sm.vp_max, kDt)), eng(sm.sites, opt),
        box(sm.subdomain, eng.layout(), sm.grid, 0, 1), sources(scene, box),
        nsteps(long(std::ceil(scene.time.duration / kDt - 1e-9))) {
    for (const auto &f : sources.mine())
      eng.add_source(f);
  }
};

// u_c at the cubic-grid site p (i + j + k even), read from the engine.
double site_u(const Eng &eng, int c, const std::array<int, 3> &p) {
  const auto &st = eng.state();
  const auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), c == 0   ? st.ux
                                                                          : c == 1 ? st.uy
                                                                                   : st.uz);
  return f(eng.layout().index(p[0], p[1], FccLayout::m_of(p[2])));
}

std::vector<double> read_dataset(const std::string &file, const std::string &ds) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t sp = H5Dget_space(d);
  std::vector<double> v(std::size_t(H5Sget_simple_extent_npoints(sp)));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

std::vector<unsigned char> bytes_of(const std::vector<double> &v) {
  const auto *b = reinterpret_cast<const unsigned char *>(v.data());
  return {b, b + v.size() * sizeof(double)};
}

} // namespace

TEST_CASE("the gathers put each rank's items and boxes where the whole grid has them",
          "[run][tasks][gather]") {
  // Items owned by ranks 1, 0, 1, 2: each rank holds its own in order.
  const std::vector<int> owner{1, 0, 1, 2};
  const std::vector<double> all{10, 20, 30, 40};
  std::vector<std::vector<unsigned char>> parts(3);
  for (int r = 0; r < 3; ++r)
    parts[r] = owned_items(bytes_of(all), sizeof(double), owner, r);
  CHECK(parts[1] == bytes_of({10, 30}));
  CHECK(parts[2] == bytes_of({40}));
  CHECK(assemble_owned_items(parts, sizeof(double), owner) == bytes_of(all));
  // One rank: the gather gives the local data.
  const std::vector<int> mine_only(4, 0);
  CHECK(gather_owned_items(bytes_of(all), sizeof(double), mine_only, world_size() > 1) ==
        bytes_of(all));

  // A padded field of a 12 x 8 x 6 grid cut into 2 x 2 boxes (their halos
  // included) and put back: the interior rows come back as they were.
  const FccLayout G(12, 8, 6);
  std::vector<float> whole(G.padded_size());
  for (std::size_t s = 0; s < whole.size(); ++s)
    whole[s] = float(s) + 0.5f;
  const Decomposition d = plan_decomposition({12, 8, 6}, 4, {2, 2, 1});
  std::vector<std::vector<unsigned char>> rows(4);
  for (int r = 0; r < 4; ++r) {
    const Box bx = box_of(d, d.coords_of(r));
    const FccLayout L(bx.points[0], bx.points[1], bx.points[2]);
    std::vector<float> box(L.padded_size(), -1.0f);
    box_of_state(whole.data(), G, L, bx.origin, sizeof(float), box.data());
    // The box's halo holds the neighbours' rows (or G's padding).
    CHECK(box[L.index(-1, 0, 1)] == whole[G.index(bx.origin[0] - 1, bx.origin[1], 1)]);
    rows[r] = box_rows(box.data(), L, sizeof(float));
  }
  std::vector<float> back(G.padded_size(), 0.0f);
  assemble_box_rows(rows, d, G, sizeof(float), back.data());
  for (int i = 0; i < G.nx; ++i)
    for (int j = 0; j < G.ny; ++j)
      for (int m = 0; m < G.nzh; ++m)
        REQUIRE(back[G.index(i, j, m)] == whole[G.index(i, j, m)]);
  CHECK(back[G.index(-1, 0, 1)] == 0.0f); // halo rows are not gathered

  // A volume's box: [L.nx][L.ny][L.nz] of the whole [nx][ny][nz].
  std::vector<double> vol(12 * 8 * 6);
  for (std::size_t q = 0; q < vol.size(); ++q)
    vol[q] = double(q);
  const Box b3 = box_of(d, d.coords_of(3));
  const FccLayout L3(b3.points[0], b3.points[1], b3.points[2]);
  const auto part = box_of_volume(vol.data(), G, L3, b3.origin);
  REQUIRE(part.size() == std::size_t(L3.nx) * L3.ny * L3.nz);
  CHECK(part[(1 * L3.ny + 2) * L3.nz + 3] ==
        vol[((b3.origin[0] + 1) * 8 + b3.origin[1] + 2) * 6 + 3]);
}

TEST_CASE("the sources' site forces add up to the force, and their time function is the Ricker",
          "[run][tasks]") {
  const fs::path dir = temp_dir("sources");
  Run run(small_scene(dir));
  REQUIRE(run.sources.mine().size() == 1);
  double total[3] = {0, 0, 0};
  for (const SiteForce &f : run.sources.mine()[0])
    for (int c = 0; c < 3; ++c)
      total[c] += f.f[c];
  CHECK(total[0] == Approx(0.0).margin(1e-3));
  CHECK(total[1] == Approx(0.6e9));
  CHECK(total[2] == Approx(0.8e9));
  const double f0 = 25.0, t0 = 1.2 / f0;
  CHECK(run.sources.end() == Approx(t0 + 1.5 / f0));
  for (double t : {0.0, 0.02, 0.048, 0.07}) {
    const double tau = M_PI * f0 * (t - t0);
    CHECK(run.sources.amplitudes(t)[0] ==
          Approx((1 - 2 * tau * tau) * std::exp(-tau * tau)).margin(1e-12));
  }
}

TEST_CASE("the receivers' samples are the displacement interpolated by hand at that step",
          "[run][tasks]") {
  const fs::path dir = temp_dir("receivers");
  Run run(small_scene(dir, "receiver_every = 3\n"));
  Receivers<float, Space> rx(run.scene, run.box, run.nsteps, run.eng);
  REQUIRE(rx.samples() == int(run.nsteps / 3) + 1);
  const GridSpec &g = run.scene.grid;
  std::vector<std::vector<double>> want(6); // [3 r + c][sample], by hand
  for (long n = 0; n <= 30; ++n) {
    rx.record(n);
    if (n % 3 == 0)
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) {
          double u = 0;
          for (const SiteWeight &sw :
               spread_weights(run.scene.receivers[r].position, g.spacing, g.points, g.origin))
            u += sw.w * site_u(run.eng, c, sw.site);
          want[3 * r + c].push_back(u);
        }
    run.eng.step(run.sources.amplitudes(n * kDt));
  }
  const auto rec = rx.gathered();
  double peak = 0;
  for (const auto &w : want)
    for (double x : w)
      peak = std::max(peak, std::abs(x));
  REQUIRE(peak > 0);
  for (int rc = 0; rc < 6; ++rc)
    for (std::size_t q = 0; q < want[rc].size(); ++q)
      REQUIRE(double(rec(rc, q)) == Approx(want[rc][q]).margin(1e-5 * peak));
  // The traces: velocity by centred differences of those samples.
  const ReceiverTraces tr = rx.traces(rec, kDt);
  const int S = rx.samples();
  REQUIRE(tr.velocity.size() == 6 * std::size_t(S));
  const double h = 3 * kDt;
  CHECK(tr.time[4] == Approx(4 * h));
  CHECK(tr.velocity[2 * S + 5] ==
        Approx((double(rec(2, 6)) - double(rec(2, 4))) / (2 * h)).margin(1e-4 * peak / h));
  CHECK(tr.velocity[0] == Approx((double(rec(0, 1)) - double(rec(0, 0))) / h).margin(1e-9));
}

TEST_CASE("the snapshot task's plane equals the field read directly", "[run][tasks]") {
  const fs::path dir = temp_dir("snapshots");
  Run run(small_scene(dir));
  std::optional<RunOutput> out;
  out.emplace(run.scene.output.folder, run.scene.output.prefix);
  const std::string partial = out->partial_path();
  Snapshots<float, Space> snaps(run.scene, run.box, kDt, run.eng, out, partial);
  const long at = std::lround(0.04 / kDt);
  std::vector<double> uz, vz; // the xz plane through y = 130 m (j = 13), by hand
  for (long n = 0; n <= at; ++n) {
    CHECK(snaps.due(n) == (n == at));
    if (n == at) {
      snaps.take(n * kDt);
      const auto &st = run.eng.state();
      const auto u = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.uz);
      const auto p = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.pz);
      const FccLayout &L = run.eng.layout();
      for (int i = 0; i < 24; ++i)
        for (int k = 0; k < 24; ++k) {
          if ((i + 13 + k) % 2 != 0) {
            uz.push_back(NAN); // not a site: the mean of its neighbours
            vz.push_back(NAN);
            continue;
          }
          const int s = L.index(i, 13, FccLayout::m_of(k));
          uz.push_back(u(s));
          vz.push_back(double((u(s) - p(s)) / float(kDt)));
        }
      break;
    }
    run.eng.step(run.sources.amplitudes(n * kDt));
  }
  REQUIRE(snaps.index() == 1);
  REQUIRE(snaps.taken().size() == 2);
  CHECK(snaps.taken()[0].through == Approx(130.0));
  const std::string file = out->finish();
  const auto got_u = read_dataset(file, "/snapshots/xz/uz/000000");
  const auto got_v = read_dataset(file, "/snapshots/xz/vz/000000");
  REQUIRE(got_u.size() == uz.size());
  double peak = 0;
  int sites = 0;
  for (std::size_t q = 0; q < uz.size(); ++q) {
    if (std::isnan(uz[q]))
      continue;
    ++sites;
    peak = std::max(peak, std::abs(uz[q]));
    REQUIRE(got_u[q] == uz[q]); // a site's value, stored as float: exactly
    REQUIRE(got_v[q] == vz[q]);
  }
  CHECK(sites == 24 * 24 / 2);
  CHECK(peak > 0);
}

TEST_CASE("a checkpoint task's restart gives back the state it wrote, bit for bit",
          "[run][tasks][checkpoint]") {
  const fs::path dir = temp_dir("checkpoint");
  const Scene scene = small_scene(dir);
  Run a(scene);
  std::optional<RunOutput> out;
  out.emplace(scene.output.folder, scene.output.prefix);
  const std::string partial = out->partial_path();
  Receivers<float, Space> rx(scene, a.box, a.nsteps, a.eng);
  Snapshots<float, Space> snaps(scene, a.box, kDt, a.eng, out, partial);
  EnergyCheck energy(scene, a.sources.end(), SourceDisplacement{}, 4, partial);
  energy.set_reference(12.5);
  CheckpointTask<float, Space> ckpt(scene, a.sm, a.box, kDt, a.nsteps, a.eng, rx, snaps, energy);
  for (long n = 0; n < 17; ++n) {
    rx.record(n);
    a.eng.step(a.sources.amplitudes(n * kDt));
  }
  std::ostringstream log;
  ckpt.after_step(17, 0.0, SIGTERM, log); // a signal: written whatever the period
  CHECK(log.str().find("checkpoint at step 17") != std::string::npos);
  REQUIRE(fs::exists(ckpt.path()));

  Run b(scene);
  std::optional<RunOutput> out_b;
  out_b.emplace((dir / "b").string(), "t");
  Receivers<float, Space> rx_b(scene, b.box, b.nsteps, b.eng);
  Snapshots<float, Space> snaps_b(scene, b.box, kDt, b.eng, out_b, out_b->partial_path());
  EnergyCheck energy_b(scene, b.sources.end(), SourceDisplacement{}, 4, partial);
  CheckpointTask<float, Space> ckpt_b(scene, b.sm, b.box, kDt, b.nsteps, b.eng, rx_b, snaps_b,
                                      energy_b);
  CHECK(ckpt_b.restart(ckpt.path(), log) == 17);
  CHECK(b.eng.time() == a.eng.time());
  CHECK(energy_b.reference() == 12.5);
  const auto &sa = a.eng.state(), &sb = b.eng.state();
  for (auto [fa, fb] : {std::pair{sa.ux, sb.ux}, {sa.uz, sb.uz}, {sa.pz, sb.pz}}) {
    const auto ha = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fa);
    const auto hb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fb);
    REQUIRE(std::memcmp(ha.data(), hb.data(), ha.size() * sizeof(float)) == 0);
  }
  const auto ra = rx.gathered(), rb = rx_b.gathered();
  REQUIRE(std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(float)) == 0);

  // Another time step is another scene, and the message names the item.
  const std::string k1 = scene_key(scene, a.sm, kDt, a.nsteps, 4),
                    k2 = scene_key(scene, a.sm, 0.001, a.nsteps, 4);
  CHECK(key_difference(k1, k2) == "checkpoint dt=0.002, this scene dt=0.001");
}

namespace {

// A stand-in for the engine: the energies and extremes the check is given.
struct MockEngine {
  double t = 0, kinetic = 0, potential = 0, u = 1e-6;
  bool finite = true;
  int energies = 0; // calls
  Eng::Energy energy() {
    ++energies;
    return {kinetic, potential};
  }
  Eng::Extreme max_displacement() const { return {u, {1, 2, 3}, finite}; }
  double time() const { return t; }
};

} // namespace

TEST_CASE("the energy check stops a run whose energy grows 100x past the sources' input",
          "[run][tasks]") {
  const Scene scene = small_scene(temp_dir("energy"), "energy_every = 4\n");
  SourceDisplacement near;
  near.over = 1e10;
  near.total = 1e-6;
  EnergyCheck check(scene, 0.05, near, 4, "t.h5.partial");
  MockEngine e;
  // Until the sources stop (0.05 s), energies set the reference: 2 J.
  e.t = 0.04;
  e.kinetic = 1.5;
  e.potential = 0.5;
  check.after_step(4, 1000, e);
  CHECK(check.reference() == 2.0);
  check.after_step(5, 1000, e); // not a multiple of 4: not checked
  CHECK(e.energies == 1);
  e.t = 0.1;
  e.kinetic = 150; // 75x: allowed
  check.after_step(8, 1000, e);
  CHECK(e.energies == 2);
  e.kinetic = 201;                                        // above 100 x 2 J
  CHECK_THROWS_AS(check.after_step(9, 9, e), RunStopped); // the last step is always checked
  try {
    check.after_step(12, 1000, e);
  } catch (const RunStopped &x) {
    CHECK(std::string(x.what()).find("energy 201") != std::string::npos);
    CHECK(std::string(x.what()).find("output left as t.h5.partial") != std::string::npos);
  }
  // A non-finite displacement stops it too.
  e.kinetic = 1;
  e.finite = false;
  CHECK_THROWS_WITH(check.after_step(16, 1000, e),
                    Catch::Contains("non-finite displacement at step 16"));
}

TEST_CASE("the progress line's ETA follows from the steps done and the time taken",
          "[run][tasks]") {
  CHECK(eta(0) == "0m00s");
  CHECK(eta(125.4) == "2m05s");
  CHECK(eta(3725) == "1h02m");
  CHECK(eta(INFINITY) == "?");
  // 50 of 100 steps in 10 s: 5 steps/s, 50 left, 10 s; 1e6 sites at 5 M updates/s.
  const std::string a = Progress::line(50, 100, 0, 0.25, 10.0, 1e6);
  CHECK(a.find("step 50/100") != std::string::npos);
  CHECK(a.find("elapsed 0m10s  ETA 0m10s") != std::string::npos);
  CHECK(a.find("(5.00 M particle updates/s)") != std::string::npos);
  // Restarted at step 40: 10 steps in 10 s, 50 left at 1 step/s.
  CHECK(Progress::line(50, 100, 40, 0.25, 10.0, 1e6).find("ETA 0m50s") != std::string::npos);
  // Reported every 5 s and at the last step.
  Progress p(100, 1e6);
  std::ostringstream log;
  p.report(1, 0, 0.0, 1.0, log);
  CHECK(log.str().empty());
  p.report(2, 0, 0.0, 5.5, log);
  CHECK(log.str().find("step 2/100") != std::string::npos);
  log.str("");
  p.report(3, 0, 0.0, 6.0, log);
  CHECK(log.str().empty());
  p.report(100, 0, 0.0, 6.5, log);
  CHECK(log.str().find("step 100/100") != std::string::npos);
  CHECK(p.elapsed() >= 0);
}

namespace {
extern "C" void test_handler(int) {}
} // namespace

TEST_CASE("stop signals: a SIGINT or a test's stop step stops the run, and the handlers come back",
          "[run][tasks]") {
  const auto before = std::signal(SIGINT, test_handler);
  {
    const StopSignals signals(5, world_size() > 1);
    CHECK(signals.pending(1) == 0);
    CHECK(signals.pending(5) == SIGTERM);
    std::raise(SIGINT);
    CHECK(signals.pending(1) == SIGINT);
    std::ostringstream log;
    try {
      StopSignals::stop(SIGINT, 7, "c.h5", log);
      FAIL("stop() returned");
    } catch (const Interrupted &e) {
      CHECK(e.status == 130);
      CHECK(e.step == 7);
      CHECK(e.checkpoint == "c.h5");
    }
    CHECK(log.str() == "interrupted at step 7: checkpoint written to c.h5\n");
    CHECK_THROWS_WITH(StopSignals::stop(SIGTERM, 7, "c.h5", log),
                      Catch::Contains("interrupted at step 7"));
  }
  CHECK(std::signal(SIGINT, before) == test_handler);
}

TEST_CASE("the SEG-Y task writes the traces as IEEE big-endian floats, and refuses no receivers",
          "[run][tasks][segy]") {
  const fs::path dir = temp_dir("segy");
  const Scene scene = small_scene(dir, "segy = true\n");
  CHECK_THROWS_WITH(SegyTraces(scene, 0, 0.002, 10), Catch::Contains("no receivers"));
  CHECK_THROWS_AS(SegyTraces(scene, 2, 1.0, 10), InputError); // 1 s: over 65535 us
  const SegyTraces segy(scene, 2, 0.002, 5);
  ReceiverTraces tr;
  tr.names = {"a", "b"};
  tr.positions = {143, 121, 126, 104, 137.5, 112};
  tr.interval_s = 0.002;
  tr.samples = 5;
  for (int q = 0; q < 30; ++q)
    tr.displacement.push_back(1e-6 * (q + 1) * (q % 2 ? -1 : 1));
  segy.write(tr);
  std::ifstream f(dir / "t.sgy", std::ios::binary);
  REQUIRE(f);
  const std::vector<unsigned char> b((std::istreambuf_iterator<char>(f)),
                                     std::istreambuf_iterator<char>());
  REQUIRE(b.size() == 3600 + 6 * (240 + 4 * 5)); // text and binary headers, 6 traces
  CHECK(!fs::exists(dir / "t_velocity.sgy"));
  // Trace 4 (receiver b, y), sample 2: [nr][3][samples] index 22.
  const std::size_t at = 3600 + 4 * (240 + 20) + 240 + 2 * 4;
  const std::uint32_t bits = std::uint32_t(b[at]) << 24 | std::uint32_t(b[at + 1]) << 16 |
                             std::uint32_t(b[at + 2]) << 8 | b[at + 3];
  float v;
  std::memcpy(&v, &bits, 4);
  CHECK(v == float(1e-6 * 23));
}
