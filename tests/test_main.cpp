// Catch2 runner that brackets every test with Kokkos::initialize/finalize, so
// that tests written against TEST_EXECSPACE run on every enabled backend.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "dlm/engine/flush_subnormals.hpp"

#include <Kokkos_Core.hpp>

#include <cstdlib>

int main(int argc, char *argv[]) {
  // As dlm itself does (run/main.cpp): without this, Kokkos 3.4 prints its
  // OMP_PROC_BIND advice when ctest lists the cases, and catch_discover_tests
  // takes each line of it for a test name.
  setenv("OMP_PROC_BIND", "false", /*overwrite=*/0);
  Kokkos::ScopeGuard kokkos(argc, argv);
  dlm::flush_subnormals(); // as dlm run does
  return Catch::Session().run(argc, argv);
}
