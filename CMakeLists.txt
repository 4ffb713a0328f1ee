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
  src/certificate.cpp
  src/reference.cpp
  src/continuum.cpp
  src/group_velocity.cpp)
target_include_directories(dlm_host PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlm_host PUBLIC Eigen3::Eigen)
# The continuum reference sums many wavenumbers; OpenMP shares them out.
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(dlm_host PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_options(dlm_host PRIVATE -Wall -Wextra)

# Device side and command line.
add_library(dlm_engine STATIC
  src/info.cpp
  src/engine.cpp
  src/source.cpp
  src/run.cpp
  src/cli_medium.cpp
  src/scene.cpp
  src/output.cpp
  src/checkpoint.cpp)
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
# CUDA: nvcc_wrapper compiles every .cpp as CUDA. Eigen is only used on the
# host, so keep it from annotating itself __host__ __device__ (which floods
# the build with nvcc warnings from inside Eigen). Sources without Kokkos go
# straight to the host compiler (marked --host-only, run by the launcher
# cmake/nvcc-host-only.sh): faster, and nvcc's front end rejects toml++
# (src/scene.cpp).
set(DLM_HOST_ONLY_SOURCES src/lattice.cpp src/springs.cpp src/medium.cpp src/stiffness.cpp
  src/certificate.cpp src/reference.cpp src/continuum.cpp src/group_velocity.cpp
  src/source.cpp src/cli_medium.cpp src/scene.cpp src/output.cpp
  src/checkpoint.cpp src/gather_table_gen.cpp)
set(DLM_HOST_ONLY_TESTS tests/test_lattice.cpp tests/test_stiffness.cpp
  tests/test_certificate.cpp tests/test_scene.cpp tests/test_output.cpp
  tests/test_continuum.cpp)
set(DLM_NVCC_WRAPPER OFF)
if(Kokkos_ENABLE_CUDA)
  target_compile_definitions(dlm_host PUBLIC EIGEN_NO_CUDA)
  if(CMAKE_CXX_COMPILER MATCHES "nvcc_wrapper")
    set(DLM_NVCC_WRAPPER ON)
    set_source_files_properties(${DLM_HOST_ONLY_SOURCES} PROPERTIES COMPILE_OPTIONS --host-only)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${PROJECT_SOURCE_DIR}/cmake/nvcc-host-only.sh)
    set_target_properties(dlm_host dlm_engine PROPERTIES
      CXX_COMPILER_LAUNCHER ${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()
endif()

# The spring gather's geometry as constants for the host row kernel
# (src/gather_table_gen.cpp says why), written at build time from SpringSet.
add_executable(dlm_gather_table_gen src/gather_table_gen.cpp)
target_link_libraries(dlm_gather_table_gen PRIVATE dlm_host)
set(DLM_GATHER_TABLE ${PROJECT_BINARY_DIR}/generated/dlm/gather_table.hpp)
add_custom_command(OUTPUT ${DLM_GATHER_TABLE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/generated/dlm
  COMMAND dlm_gather_table_gen ${DLM_GATHER_TABLE}
  DEPENDS dlm_gather_table_gen
  COMMENT "Writing the spring gather table")
add_custom_target(dlm_gather_table DEPENDS ${DLM_GATHER_TABLE})
add_dependencies(dlm_engine dlm_gather_table)
target_include_directories(dlm_engine PUBLIC ${PROJECT_BINARY_DIR}/generated)

add_executable(dlm src/main.cpp)
target_link_libraries(dlm PRIVATE dlm_engine CLI11::CLI11)
target_compile_options(dlm PRIVATE -Wall -Wextra)

if(DLM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(DLM_NVCC_WRAPPER AND NOT CMAKE_VERSION VERSION_LESS 3.18)
    set_source_files_properties(${DLM_HOST_ONLY_TESTS} TARGET_DIRECTORY dlm_tests
      PROPERTIES COMPILE_OPTIONS --host-only)
  endif()
endif()

add_executable(dlm_bench perf/bench.cpp)
target_link_libraries(dlm_bench PRIVATE dlm_engine)
target_compile_options(dlm_bench PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

add_executable(dlm_accuracy perf/accuracy.cpp)
target_link_libraries(dlm_accuracy PRIVATE dlm_engine)
target_compile_options(dlm_accuracy PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

add_executable(dlm_stability perf/stability.cpp)
target_link_libraries(dlm_stability PRIVATE dlm_engine)
target_compile_options(dlm_stability PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

add_executable(dlm_arrivals perf/arrivals.cpp)
target_link_libraries(dlm_arrivals PRIVATE dlm_engine)
target_compile_options(dlm_arrivals PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
