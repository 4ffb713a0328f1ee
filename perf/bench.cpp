// dlm_bench: times the fused force + Verlet step and reports million particle
// updates per second (MLUPS) for each medium representation, scalar and size,
// beside a STREAM-triad bandwidth and a peak-flops measurement taken by the
// same program on the same machine, and the roofline fraction.
//
//   dlm_bench [--sizes 64,128,256] [--steps 10] [--reps 5] [--space openmp|serial]
//             [--reps-stream 10] [--media uniform,scaled,indexed,full] [--csv FILE]
//             [--kernel auto|portable|host|both]
// --kernel picks the kernel family (engine/kernel_family.hpp); both runs the
// host rows and the portable kernels where the space has both.
// Run it once per thread count (OMP_NUM_THREADS=1, 2): perf/run_bench.sh does.
#include "dlm/engine/engine.hpp"
#include "dlm/lattice/gather_table.hpp" // generated at build time

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace dlm;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Bytes that must cross DRAM per particle update, and flops per update, for
// each kernel variant (counted from include/dlm/engine/; see perf/RESULTS.md).
struct Cost {
  double bytes, flops;
};
// Per entry: the stretch (a mul and an add per nonzero s component, less
// one add), the coefficient (angle: scale x c, x delta; bond: mean of two
// scales, x c/2, x a^2, x delta) and the force (a multiply-add per nonzero
// component of the receiver's s); then 1/a^2, 1/m and the update.
constexpr double host_gather_flops() {
  double f = 0;
  for (const auto &T : gather_table::kEntry) {
    int nz = 0, nr = 0;
    for (int l = 0; l < T.sites; ++l)
      for (int c = 0; c < 3; ++c)
        nz += T.s[l][c] != 0;
    for (int c = 0; c < 3; ++c)
      nr += T.s[T.role][c] != 0;
    f += 2 * nz - 1 + (T.sites == 3 ? 2 : 4) + 2 * nr;
  }
  return f + 3 + 3 + 3 * 5;
}

// The scaled medium's owner blocks (host, whole lattice): a multiply-add per
// nonzero block component, per owner f -= scale x sum (3 multiply-adds), then
// 1/m and the update.
constexpr double host_owner_block_flops() {
  int owners = 0;
  for (int b = 0; b < gather_table::kBlocks; ++b)
    owners += b + 1 == gather_table::kBlocks ||
              gather_table::kBlock[b + 1].owner != gather_table::kBlock[b].owner;
  return 2.0 * gather_table::kBlockNonzeros + 6.0 * owners + 3 + 3 * 5;
}

Cost cost(Representation rep, bool stencil, int scalar, bool host) {
  // u(t) read (3), u(t-dt) read and u(t+dt) written in place (6).
  double words = 9, extra_bytes = 0, flops = 0;
  if (stencil) {
    flops = 18 * (3 + 9 + 9) + 3 * 5; // differences, 3x3 block, update
  } else if (host && rep == Representation::Scaled) {
    flops = host_owner_block_flops();
  } else if (host) {
    // The host row kernel's fixed-geometry tiles: counted from the build-time
    // table, whose zero s components the compiler drops.
    flops = host_gather_flops();
  } else {
    // Device kernel, all s components: 12 bond entries: delta 6 mul + 5 add,
    // coefficient ~3, force 3 mul + 3 sub, cd 1; 108 angle entries: delta 9
    // mul + 8 add, coefficient ~1, force 6, cd 1.
    flops = 12 * (11 + 3 + 6 + 1) + 108 * (17 + 1 + 6 + 1) + 3 + 3 * 5;
  }
  if (!stencil) {
    switch (rep) {
    case Representation::Uniform:
      break;
    case Representation::Scaled:
      words += 2; // scale, 1/m
      break;
    case Representation::Indexed:
      extra_bytes += 1; // uint8 index (table in cache)
      break;
    case Representation::Full:
      words += 22; // 21 coefficients, 1/m
      break;
    }
  }
  return {words * scalar + extra_bytes, flops};
}

template <class Space> double stream_triad(std::size_t n, int reps) {
  Kokkos::View<double *, typename Space::memory_space> a("a", n), b("b", n), c("c", n);
  Kokkos::deep_copy(b, 1.0);
  Kokkos::deep_copy(c, 2.0);
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    Space().fence();
    const double t0 = now();
    Kokkos::parallel_for(
        "triad", Kokkos::RangePolicy<Space>(0, n),
        KOKKOS_LAMBDA(std::size_t i) { a(i) = b(i) + 3.0 * c(i); });
    Space().fence();
    t.push_back(now() - t0);
  }
  // The fastest repeat, as STREAM reports: a ceiling is what the machine can
  // do, and on a shared host slow repeats say nothing about that.
  return 3.0 * 8.0 * n / *std::min_element(t.begin(), t.end()) / 1e9; // GB/s
}

// Independent FMA chains, 256 bytes of them per work item (8 AVX2 registers:
// enough to cover the FMA latency of both pipes, few enough not to spill),
// written as an inner loop the compiler vectorises: the compute roof of this
// machine. (A fixed 64 chains spilled in double and halved its roof.)
template <class Scalar, class Space> double peak_gflops(int reps) {
  const int n = 1 << 12, iters = 4000;
  constexpr int W = 256 / int(sizeof(Scalar));
  Kokkos::View<Scalar *, typename Space::memory_space> out("out", n);
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    Space().fence();
    const double t0 = now();
    Kokkos::parallel_for(
        "peak", Kokkos::RangePolicy<Space>(0, n), KOKKOS_LAMBDA(int i) {
          Scalar x[W];
          for (int q = 0; q < W; ++q)
            x[q] = Scalar(i + q) * Scalar(1e-6);
          const Scalar m = Scalar(0.999999), c = Scalar(1e-7);
          for (int it = 0; it < iters; ++it)
            for (int q = 0; q < W; ++q)
              x[q] = x[q] * m + c;
          Scalar s = 0;
          for (int q = 0; q < W; ++q)
            s += x[q];
          out(i) = s;
        });
    Space().fence();
    t.push_back(now() - t0);
  }
  return 2.0 * W * iters * double(n) / *std::min_element(t.begin(), t.end()) / 1e9; // fastest
}

SiteMedium make_medium(Representation rep, int n) {
  const double a = 5.0;
  const Medium igel = igel1995(3000, 2000, VoigtOrder::Paper);
  SiteMedium med = uniform_site_medium(igel, a, {n, n, n});
  const std::size_t np = med.layout.padded_size();
  med.rep = rep;
  if (rep == Representation::Scaled) {
    med.scale.assign(np, 1.0);
    med.mass.assign(np, med.table_mass[0]);
    for (std::size_t s = 0; s < np; ++s)
      med.scale[s] = 0.8 + 0.4 * double((s * 2654435761u) % 1000) / 1000.0;
  } else if (rep == Representation::Indexed) {
    med.table.push_back(med.table[0]);
    med.table_mass.push_back(med.table_mass[0] * 1.1);
    med.index.assign(np, 0);
    for (std::size_t s = 0; s < np; ++s)
      med.index[s] = std::uint8_t((s / 97) % 2);
  } else if (rep == Representation::Full) {
    med.full.assign(np, med.table[0]);
    med.mass.assign(np, med.table_mass[0]);
  }
  return med;
}

struct Row {
  std::string space, scalar, rep, kernel;
  int threads, n;
  long sites;
  double mlups, bytes, flops, bw_gbs, gflops;
  double mlups_min, mlups_max; // slowest and fastest repeat
  std::string family;          // host or portable (engine/kernel_family.hpp)
};

template <class Scalar, class Space>
Row bench_one(Representation rep, KernelFamily family, int n, int steps, int reps, double bw,
              double peak) {
  const SiteMedium med = make_medium(rep, n);
  EngineOptions opt;
  opt.dt = 1e-4;
  opt.absorber.thickness = {0, 0, 0, 0, 0, 0};
  opt.kernel = family;
  Engine<Scalar, Space> eng(med, opt);
  eng.step(); // warm-up
  eng.step();
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    Space().fence();
    const double t0 = now();
    for (int s = 0; s < steps; ++s)
      eng.step();
    Space().fence();
    t.push_back(now() - t0);
  }
  const long sites = long(med.layout.sites());
  const double mlups = double(sites) * steps / median(t) / 1e6;
  const double slowest = *std::max_element(t.begin(), t.end()),
               fastest = *std::min_element(t.begin(), t.end());
  const bool host = eng.kernel_family() == KernelFamily::Host;
  const Cost c = cost(rep, eng.uses_stencil(), int(sizeof(Scalar)), host);
  Row row{Space::name(),
          sizeof(Scalar) == 4 ? "float" : "double",
          to_string(rep),
          eng.uses_stencil()                      ? "stencil"
          : host && rep == Representation::Scaled ? "blocks"
                                                  : "springs",
          Space().concurrency(),
          n,
          sites,
          mlups,
          c.bytes,
          c.flops,
          bw,
          peak,
          double(sites) * steps / slowest / 1e6,
          double(sites) * steps / fastest / 1e6,
          to_string(eng.kernel_family())};
  return row;
}

std::vector<int> parse_list(const std::string &s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ','))
    v.push_back(std::stoi(tok));
  return v;
}

template <class Space>
void run_space(const std::vector<int> &sizes, int steps, int reps, const std::string &media,
               const std::string &kernel, std::vector<Row> &rows) {
  std::vector<KernelFamily> families;
  if (kernel == "both") {
    families.push_back(KernelFamily::Portable);
    if (kHostSpace<Space>)
      families.push_back(KernelFamily::Host);
  } else {
    families.push_back(parse_kernel_family(kernel, "--kernel"));
  }
  const double bw = stream_triad<Space>(std::size_t(1) << 25, 10);
  const double pf = peak_gflops<float, Space>(5), pd = peak_gflops<double, Space>(5);
  std::printf("# %s, %d threads: STREAM triad %.2f GB/s, peak %.1f GFLOP/s float, %.1f double\n",
              Space::name(), Space().concurrency(), bw, pf, pd);
  for (int n : sizes)
    for (Representation rep : {Representation::Uniform, Representation::Scaled,
                               Representation::Indexed, Representation::Full}) {
      if (media.find(to_string(rep)) == std::string::npos)
        continue;
      for (KernelFamily family : families) {
        rows.push_back(bench_one<float, Space>(rep, family, n, steps, reps, bw, pf));
        rows.push_back(bench_one<double, Space>(rep, family, n, steps, reps, bw, pd));
        for (int q = 2; q > 0; --q) {
          const Row &r = rows[rows.size() - q];
          const double roof = std::min(r.bw_gbs * 1e3 / r.bytes, r.gflops * 1e3 / r.flops);
          std::printf("%-7s %2d thr %-6s %-8s %-8s %-8s %4d^3 %9ld sites %8.2f MLUPS  roof %8.2f "
                      "(%s)  %5.1f %%\n",
                      r.space.c_str(), r.threads, r.scalar.c_str(), r.rep.c_str(), r.family.c_str(),
                      r.kernel.c_str(), r.n, r.sites, r.mlups, roof,
                      r.bw_gbs * 1e3 / r.bytes < r.gflops * 1e3 / r.flops ? "memory" : "compute",
                      100 * r.mlups / roof);
          std::fflush(stdout);
        }
      }
    }
}

} // namespace

int main(int argc, char **argv) {
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<int> sizes{64, 128, 256};
  int steps = 10, reps = 5;
  std::string space = "default", csv, media = "uniform,scaled,indexed,full", kernel = "auto";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--sizes")
      sizes = parse_list(next());
    else if (a == "--steps")
      steps = std::stoi(next());
    else if (a == "--reps")
      reps = std::stoi(next());
    else if (a == "--space")
      space = next();
    else if (a == "--csv")
      csv = next();
    else if (a == "--media")
      media = next();
    else if (a == "--kernel")
      kernel = next();
  }
  if (kernel != "both") {
    try {
      parse_kernel_family(kernel, "--kernel");
    } catch (const std::exception &e) {
      std::fprintf(stderr, "dlm_bench: %s (or \"both\")\n", e.what());
      return 2;
    }
  }
  std::vector<Row> rows;
#ifdef KOKKOS_ENABLE_SERIAL
  if (space == "serial")
    run_space<Kokkos::Serial>(sizes, steps, reps, media, kernel, rows);
#endif
  if (space == "default")
    run_space<Kokkos::DefaultExecutionSpace>(sizes, steps, reps, media, kernel, rows);
  if (!csv.empty()) {
    std::ofstream f(csv, std::ios::app);
    for (const auto &r : rows)
      f << r.space << "," << r.threads << "," << r.scalar << "," << r.rep << "," << r.kernel << ","
        << r.n << "," << r.sites << "," << r.mlups << "," << r.bytes << "," << r.flops << ","
        << r.bw_gbs << "," << r.gflops << "," << r.mlups_min << "," << r.mlups_max << ","
        << r.family << "\n";
  }
  return 0;
}
