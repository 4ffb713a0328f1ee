#include "dlm/run/info.hpp"

#include <Kokkos_Core.hpp>
#include <fmt/format.h>

namespace dlm {

BuildInfo build_info() {
  BuildInfo info;
  info.dlm_version = DLM_VERSION;
  info.kokkos_version = fmt::format("{}.{}.{}", KOKKOS_VERSION / 10000,
                                    (KOKKOS_VERSION / 100) % 100, KOKKOS_VERSION % 100);
#ifdef KOKKOS_ENABLE_CUDA
  info.backends.push_back(Kokkos::Cuda::name());
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  info.backends.push_back(Kokkos::OpenMP::name());
#endif
#ifdef KOKKOS_ENABLE_SERIAL
  info.backends.push_back(Kokkos::Serial::name());
#endif
  info.default_execution_space = Kokkos::DefaultExecutionSpace::name();
  info.concurrency = Kokkos::DefaultExecutionSpace().concurrency();
  return info;
}

std::string format_build_info(const BuildInfo &info) {
  std::string backends;
  for (const auto &b : info.backends)
    backends += (backends.empty() ? "" : ", ") + b;
  return fmt::format("dlm {}\n"
                     "Kokkos {}\n"
                     "backends: {}\n"
                     "default execution space: {}\n"
                     "concurrency: {}\n",
                     info.dlm_version, info.kokkos_version, backends, info.default_execution_space,
                     info.concurrency);
}

} // namespace dlm
