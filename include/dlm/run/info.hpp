// Build and runtime facts: version, Kokkos version, backends, default space.
#pragma once
#include <string>
#include <vector>

namespace dlm {

struct BuildInfo {
  std::string dlm_version;
  std::string kokkos_version;
  std::vector<std::string> backends;   // every enabled Kokkos execution space
  std::string default_execution_space; // Kokkos::DefaultExecutionSpace::name()
  int concurrency = 0;                 // of the default execution space
};

// Requires Kokkos to be initialised.
BuildInfo build_info();
std::string format_build_info(const BuildInfo &info);

} // namespace dlm
