// dlm_copy_bw: the device's copy bandwidth, b(i) = a(i) over float arrays, as
// the reference for the GPU table's "% of copy bandwidth" (perf/gpu/run.sh).
// dlm_bench's STREAM triad is the CPU tables' reference; a copy is the
// simplest measure of what the memory can stream to and from one kernel.
//
//   dlm_copy_bw [MiB per array, default 1024] [repeats, default 20]
// Prints "copy_gbs <fastest> <median>" (GB/s, 1e9 bytes, read + write).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char **argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  const std::size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 1024;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 20;
  const std::size_t n = mib * 1024 * 1024 / sizeof(float);
  Kokkos::View<float *> a("a", n), b("b", n);
  Kokkos::deep_copy(a, 1.0f);
  auto copy = [&] {
    Kokkos::parallel_for(
        "copy", Kokkos::RangePolicy<>(0, n), KOKKOS_LAMBDA(std::size_t i) { b(i) = a(i); });
  };
  copy(); // warm-up: first touch and launch set-up are not bandwidth
  Kokkos::fence();
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    copy();
    Kokkos::fence();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  const double bytes = 2.0 * sizeof(float) * double(n);
  std::printf("# %s, %zu MiB per array, %d repeats\n", Kokkos::DefaultExecutionSpace::name(), mib,
              reps);
  std::printf("copy_gbs %.1f %.1f\n", bytes / t.front() / 1e9, bytes / t[t.size() / 2] / 1e9);
  return 0;
}
