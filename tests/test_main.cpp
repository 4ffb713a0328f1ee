// Catch2 runner that brackets every test with Kokkos::initialize/finalize, so
// that tests written against TEST_EXECSPACE run on every enabled backend.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <Kokkos_Core.hpp>

int main(int argc, char *argv[]) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  return Catch::Session().run(argc, argv);
}
