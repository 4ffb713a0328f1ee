// The list of Kokkos execution spaces every backend-generic test runs on.
// Use: TEMPLATE_LIST_TEST_CASE("name", "[tag]", dlm::test::ExecSpaces) and
// write the test against TestType (alias it as TEST_EXECSPACE).
#pragma once
#include <Kokkos_Core.hpp>
#include <tuple>

namespace dlm::test {

using ExecSpaces = std::tuple<
#ifdef KOKKOS_ENABLE_CUDA
    Kokkos::Cuda,
#endif
#ifdef KOKKOS_ENABLE_OPENMP
    Kokkos::OpenMP,
#endif
#ifdef KOKKOS_ENABLE_SERIAL
    Kokkos::Serial
#endif
    >;

} // namespace dlm::test
