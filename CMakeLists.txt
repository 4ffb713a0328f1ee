cmake_minimum_required(VERSION 3.16)
project(dlm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DLM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DLM_NATIVE "Compile dlm's own code for this machine's CPU (-march=native)" ON)
set(DLM_KOKKOS_PREFIX "${PROJECT_SOURCE_DIR}/.deps/kokkos" CACHE PATH
    "Prefix made by scripts/bootstrap-kokkos.sh (ignored when Kokkos_ROOT is given)")
set(DLM_REQUIRE_BACKENDS "OpenMP;Serial" CACHE STRING
    "Kokkos backends that must be enabled (e.g. Cuda for a GPU build)")

include(cmake/DlmDependencies.cmake)

# Host side: geometry, media, stiffness inversion, certificate. No Kokkos here,
# so it compiles quickly and can be tested without a device.
add_library(dlm_host STATIC
  src/lattice.cpp
  src/springs.cpp
  src/medium.cpp
  src/stiffness.cpp
  src/certificate.cpp)
target_include_directories(dlm_host PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlm_host PUBLIC Eigen3::Eigen)
target_compile_options(dlm_host PRIVATE -Wall -Wextra)

# Device side and command line.
add_library(dlm_engine STATIC
  src/info.cpp
  src/engine.cpp
  src/source.cpp
  src/run.cpp
  src/cli_medium.cpp
  src/scene.cpp
  src/output.cpp)
target_include_directories(dlm_engine PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlm_engine PUBLIC dlm_host Kokkos::kokkos Kokkos::kokkoskernels
  fmt::fmt HDF5::HDF5 tomlplusplus::tomlplusplus)
target_compile_definitions(dlm_engine PUBLIC DLM_VERSION="${PROJECT_VERSION}")
target_compile_options(dlm_engine PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

# Host kernels vectorise over rows of sites; AVX2/FMA doubles their width.
# AVX-512 stays off: GCC 12 warns falsely inside Eigen's AVX-512 paths.
if(DLM_NATIVE AND NOT Kokkos_ENABLE_CUDA)
  target_compile_options(dlm_host PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-march=native -mno-avx512f>)
endif()

add_executable(dlm src/main.cpp)
target_link_libraries(dlm PRIVATE dlm_engine CLI11::CLI11)
target_compile_options(dlm PRIVATE -Wall -Wextra)

if(DLM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

add_executable(dlm_bench perf/bench.cpp)
target_link_libraries(dlm_bench PRIVATE dlm_engine)
target_compile_options(dlm_bench PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
