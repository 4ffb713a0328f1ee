cmake_minimum_required(VERSION 3.16)
# Kokkos prefix, required backends, and for -DKokkos_ENABLE_CUDA=ON the CUDA
# Kokkos and its nvcc_wrapper: decided before project() picks a compiler.
include(cmake/DlmKokkosRequest.cmake)
project(dlm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DLM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DLM_NATIVE "Compile dlm's own code for this machine's CPU (-march=native)" ON)

include(cmake/DlmDependencies.cmake)

option(DLM_BUILD_PERF "Build the benchmark and verification programs in perf/" OFF)

# The pipeline, one folder each (README.md, Code map):
#   scene -> medium on the sites -> lattice (springs, stiffness inversion,
#   certificate) -> engine (state, kernels) -> io; run/ drives it, verify/
#   holds the exact references that only tests and perf link.
# The folders are layers, core < lattice < parallel < scene < io < medium <
# engine < plan < verify < run: no #include goes up (ctest include_layers).

# Host side without Kokkos: scene, media, lattice, file formats.
add_library(dlm_host STATIC
  src/scene/scene.cpp
  src/scene/toml_fields.cpp
  src/scene/scene_grid_time.cpp
  src/scene/scene_boundary.cpp
  src/scene/scene_media.cpp
  src/scene/scene_sources.cpp
  src/scene/scene_output.cpp
  src/scene/scene_overrides.cpp
  src/scene/source.cpp
  src/scene/thrust_fold.cpp
  src/core/medium.cpp
  src/core/lanczos.cpp
  src/lattice/site_medium.cpp
  src/medium/scene_medium.cpp
  src/medium/cell_media.cpp
  src/lattice/lattice.cpp
  src/lattice/springs.cpp
  src/lattice/stiffness.cpp
  src/lattice/certificate.cpp
  src/lattice/positive_form.cpp
  src/lattice/octahedral_form.cpp
  src/plan/accuracy_plan.cpp
  src/plan/echo.cpp
  src/io/model_file.cpp
  src/io/output.cpp
  src/io/checkpoint.cpp
  src/io/segy_model.cpp
  src/io/segy_output.cpp
  src/parallel/decomposition.cpp
  src/parallel/ranks.cpp
  src/io/parallel_volume.cpp
  src/io/disk_space.cpp
  src/io/gather.cpp
  src/io/hdf5_handle.cpp)
target_include_directories(dlm_host PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlm_host PUBLIC Eigen3::Eigen fmt::fmt tomlplusplus::tomlplusplus)
# SEG-Y reading and writing only in src/io/segy_*.cpp, hence PRIVATE.
target_link_libraries(dlm_host PRIVATE dlm::segyio)
target_compile_definitions(dlm_host PUBLIC DLM_VERSION="${PROJECT_VERSION}")
target_compile_options(dlm_host PRIVATE -Wall -Wextra)

# MPI (Open MPI from Debian): `mpirun -np N dlm run SCENE` decomposes the grid
# (src/parallel/). Only src/parallel/ranks.cpp calls MPI itself (parallel HDF5's
# hdf5.h includes mpi.h too).
option(DLM_ENABLE_MPI "Build with MPI domain decomposition" ON)
if(DLM_ENABLE_MPI)
  find_package(MPI COMPONENTS C)
  if(NOT MPI_C_FOUND)
    message(FATAL_ERROR "DLM_ENABLE_MPI=ON but no MPI was found: install openmpi-bin and "
      "libopenmpi-dev (scripts/setup.sh does), or configure with -DDLM_ENABLE_MPI=OFF")
  endif()
  target_link_libraries(dlm_host PUBLIC MPI::MPI_C)
  set_source_files_properties(src/parallel/ranks.cpp PROPERTIES COMPILE_DEFINITIONS DLM_HAVE_MPI)
  # Parallel HDF5 (Debian's libhdf5-openmpi-dev, installed by scripts/setup.sh):
  # every rank writes its box of volume snapshots and checkpoints into the one
  # file (src/io/parallel_volume.cpp). It replaces the serial library in the
  # whole build (one libhdf5 per program). Without it, rank 0 gathers them.
  find_path(DLM_HDF5_MPI_INCLUDE_DIR hdf5.h PATHS /usr/include/hdf5/openmpi NO_DEFAULT_PATH)
  find_library(DLM_HDF5_MPI_LIBRARY NAMES hdf5_openmpi)
  if(DLM_HDF5_MPI_INCLUDE_DIR AND DLM_HDF5_MPI_LIBRARY)
    message(STATUS "dlm: parallel HDF5 ${DLM_HDF5_MPI_LIBRARY}")
    set(DLM_PARALLEL_HDF5 ON)
  else()
    message(STATUS "dlm: no parallel HDF5 (libhdf5-openmpi-dev): rank 0 gathers volumes")
    set(DLM_PARALLEL_HDF5 OFF)
  endif()
endif()
# dlm_hdf5: the HDF5 that dlm's own files and the tests that read HDF5 use.
# Linked PRIVATE, so the engine units' flags do not depend on it.
add_library(dlm_hdf5 INTERFACE)
if(DLM_PARALLEL_HDF5)
  # OMPI_SKIP_MPICXX: hdf5.h includes mpi.h, whose C++ bindings need a library of their own.
  target_include_directories(dlm_hdf5 SYSTEM INTERFACE ${DLM_HDF5_MPI_INCLUDE_DIR})
  target_link_libraries(dlm_hdf5 INTERFACE ${DLM_HDF5_MPI_LIBRARY} MPI::MPI_C)
  target_compile_definitions(dlm_hdf5 INTERFACE DLM_PARALLEL_HDF5 OMPI_SKIP_MPICXX=1
                                                MPICH_SKIP_MPICXX=1)
else()
  target_link_libraries(dlm_hdf5 INTERFACE HDF5::HDF5)
endif()
target_link_libraries(dlm_host PRIVATE dlm_hdf5)

# The exact references (Stokes, periodic-box continuum, group velocity): tests
# and perf only. The continuum sums many wavenumbers; OpenMP shares them out.
add_library(dlm_verify STATIC
  src/verify/reference.cpp
  src/verify/continuum.cpp
  src/verify/group_velocity.cpp)
target_link_libraries(dlm_verify PUBLIC dlm_host)
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(dlm_verify PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_options(dlm_verify PRIVATE -Wall -Wextra)

# The engine: each (scalar, execution space) pair is instantiated once with its
# kernel launches, and the host row kernels once per scalar and medium
# representation, each in its own generated translation unit
# (include/dlm/engine/backends.hpp); everything else sees extern templates.
set(DLM_BACKENDS)
foreach(space Serial OpenMP Cuda)
  string(TOUPPER ${space} upper)
  if(Kokkos_ENABLE_${upper})
    list(APPEND DLM_BACKENDS ${space})
  endif()
endforeach()
set(DLM_INSTANTIATIONS)
set(dlm_eti_dir ${PROJECT_BINARY_DIR}/generated/eti)
# Writes a generated unit, touching it only when its text changes.
function(dlm_write_unit file text)
  file(WRITE ${file}.new "${text}")
  configure_file(${file}.new ${file} COPYONLY)
  set(DLM_INSTANTIATIONS ${DLM_INSTANTIATIONS} ${file} PARENT_SCOPE)
endfunction()
foreach(space IN LISTS DLM_BACKENDS)
  foreach(scalar float double)
    set(pair "${scalar}, Kokkos::${space}")
    set(mem "${scalar}, Kokkos::${space}::memory_space")
    set(text "// Generated by CMakeLists.txt: the engine and its launches for one (scalar, space).\n")
    string(APPEND text "#include \"dlm/engine/engine.tpp\"\n#include \"dlm/engine/launch.tpp\"\n")
    string(APPEND text "#include \"dlm/engine/pml_passes.tpp\"\n")
    string(APPEND text "template class dlm::Engine<${pair}>;\n")
    foreach(part GridHalo AbsorbingLayers SiteSources SiteReceivers)
      string(APPEND text "template class dlm::${part}<${pair}>;\n")
    endforeach()
    string(APPEND text "template class dlm::PmlPasses<${pair}>;\n")
    string(APPEND text "template struct dlm::StencilLaunch<${pair}>;\n")
    foreach(coef Uniform Scaled Indexed Full)
      string(APPEND text "template struct dlm::SpringLaunch<${pair}, dlm::${coef}Coef<${mem}>>;\n")
    endforeach()
    dlm_write_unit(${dlm_eti_dir}/engine_${scalar}_${space}.cpp "${text}")
    set(text "// Generated by CMakeLists.txt: the octahedral PML's passes for one (scalar, space).\n")
    string(APPEND text "#include \"dlm/engine/octahedral_pml.tpp\"\n")
    string(APPEND text "template class dlm::OctahedralPml<${pair}>;\n")
    dlm_write_unit(${dlm_eti_dir}/octahedral_pml_${scalar}_${space}.cpp "${text}")
  endforeach()
endforeach()
# The host row kernels' unrolled tiles, once per scalar and medium: Serial and
# OpenMP share the host memory space (include/dlm/engine/spring_rows.hpp).
if(Kokkos_ENABLE_SERIAL OR Kokkos_ENABLE_OPENMP)
  foreach(scalar float double)
    foreach(coef Uniform Scaled Indexed Full)
      set(text "// Generated by CMakeLists.txt: the host spring rows for one (scalar, medium).\n")
      string(APPEND text "#include \"dlm/engine/spring_rows.hpp\"\n")
      string(APPEND text "template struct dlm::SpringRowKernel<${scalar}, Kokkos::HostSpace, ")
      string(APPEND text "dlm::${coef}Coef<${scalar}, Kokkos::HostSpace>>;\n")
      dlm_write_unit(${dlm_eti_dir}/spring_rows_${coef}_${scalar}.cpp "${text}")
    endforeach()
  endforeach()
endif()
add_library(dlm_engine STATIC src/engine/owner_blocks.cpp src/engine/perfectly_matched.cpp
  src/engine/pml_memory.cpp src/engine/octahedral_pml.cpp
  ${DLM_INSTANTIATIONS})
target_include_directories(dlm_engine PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlm_engine PUBLIC dlm_host Kokkos::kokkos Kokkos::kokkoskernels)
target_compile_options(dlm_engine PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

# The run driver and the command line's subcommands.
add_library(dlm_run STATIC
  src/run/run.cpp
  src/run/sources.cpp
  src/run/receivers.cpp
  src/run/snapshots.cpp
  src/run/checkpoint_task.cpp
  src/run/progress.cpp
  src/run/stop_signals.cpp
  src/run/segy_traces.cpp
  src/run/engine_options.cpp
  src/run/info.cpp
  src/run/cli_medium.cpp
  src/run/cli_plan.cpp
  src/run/operator_limit.cpp)
target_link_libraries(dlm_run PUBLIC dlm_engine CLI11::CLI11)
target_link_libraries(dlm_run PRIVATE dlm_hdf5)
# dlm plan --plot runs scripts/plot_tradeoff.py from the source tree.
target_compile_definitions(dlm_run PRIVATE DLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(dlm_run PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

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
# (src/scene/).
set(DLM_HOST_ONLY_SOURCES src/scene/scene.cpp src/scene/toml_fields.cpp
  src/scene/scene_grid_time.cpp src/scene/scene_boundary.cpp src/scene/scene_media.cpp
  src/scene/scene_sources.cpp src/scene/scene_output.cpp src/scene/scene_overrides.cpp
  src/scene/source.cpp src/scene/thrust_fold.cpp
  src/core/medium.cpp src/core/lanczos.cpp src/lattice/site_medium.cpp src/medium/scene_medium.cpp
  src/medium/cell_media.cpp
  src/lattice/lattice.cpp src/lattice/springs.cpp src/lattice/stiffness.cpp
  src/lattice/certificate.cpp src/lattice/positive_form.cpp src/lattice/octahedral_form.cpp
  src/lattice/gather_table_gen.cpp src/plan/accuracy_plan.cpp src/plan/echo.cpp
  src/io/model_file.cpp
  src/io/output.cpp src/io/checkpoint.cpp src/io/segy_model.cpp src/io/segy_output.cpp
  src/io/disk_space.cpp src/io/gather.cpp src/io/hdf5_handle.cpp
  src/parallel/decomposition.cpp src/parallel/ranks.cpp
  src/verify/reference.cpp src/verify/continuum.cpp
  src/verify/group_velocity.cpp src/run/cli_medium.cpp src/engine/owner_blocks.cpp)
set(DLM_HOST_ONLY_TESTS tests/test_lattice.cpp tests/test_stiffness.cpp
  tests/test_certificate.cpp tests/test_scene.cpp tests/test_output.cpp
  tests/test_continuum.cpp tests/test_cell_media.cpp tests/test_lanczos.cpp)
set(DLM_NVCC_WRAPPER OFF)
# Without the OpenMP backend (e.g. a CUDA + Serial Kokkos) the host row
# kernels' `#pragma omp simd` still vectorise: GCC's -fopenmp-simd honours
# them without the OpenMP runtime (and -Wunknown-pragmas stays quiet).
if(NOT Kokkos_ENABLE_OPENMP)
  target_compile_options(dlm_host PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fopenmp-simd>)
endif()
if(Kokkos_ENABLE_CUDA)
  target_compile_definitions(dlm_host PUBLIC EIGEN_NO_CUDA)
  if(CMAKE_CXX_COMPILER MATCHES "nvcc_wrapper")
    set(DLM_NVCC_WRAPPER ON)
    # nvcc's front end does not know GCC's `#pragma GCC unroll` in the host row
    # kernels (warning 1675-D); it is meant for, and passed on to, g++.
    target_compile_options(dlm_host PUBLIC
      "$<$<COMPILE_LANGUAGE:CXX>:SHELL:-Xcudafe --diag_suppress=1675>")
    set_source_files_properties(${DLM_HOST_ONLY_SOURCES} PROPERTIES COMPILE_OPTIONS --host-only)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${PROJECT_SOURCE_DIR}/cmake/nvcc-host-only.sh)
    set_target_properties(dlm_host dlm_verify dlm_engine dlm_run PROPERTIES
      CXX_COMPILER_LAUNCHER ${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()
endif()

# The spring gather's geometry as constants for the host row kernel
# (src/lattice/gather_table_gen.cpp says why), written at build time from SpringSet.
add_executable(dlm_gather_table_gen src/lattice/gather_table_gen.cpp)
target_link_libraries(dlm_gather_table_gen PRIVATE dlm_host)
set(DLM_GATHER_TABLE ${PROJECT_BINARY_DIR}/generated/dlm/lattice/gather_table.hpp)
add_custom_command(OUTPUT ${DLM_GATHER_TABLE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/generated/dlm/lattice
  COMMAND dlm_gather_table_gen ${DLM_GATHER_TABLE}
  DEPENDS dlm_gather_table_gen
  COMMENT "Writing the spring gather table")
add_custom_target(dlm_gather_table DEPENDS ${DLM_GATHER_TABLE})
add_dependencies(dlm_engine dlm_gather_table)
target_include_directories(dlm_engine PUBLIC ${PROJECT_BINARY_DIR}/generated)

add_executable(dlm src/run/main.cpp)
target_link_libraries(dlm PRIVATE dlm_run)
target_compile_options(dlm PRIVATE -Wall -Wextra)

if(DLM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(DLM_NVCC_WRAPPER AND NOT CMAKE_VERSION VERSION_LESS 3.18)
    set_source_files_properties(${DLM_HOST_ONLY_TESTS} TARGET_DIRECTORY dlm_tests
      PROPERTIES COMPILE_OPTIONS --host-only)
  endif()
endif()

# Benchmarks and verification tables: perf/run_*.sh configure with
# -DDLM_BUILD_PERF=ON.
if(DLM_BUILD_PERF)
  foreach(prog bench accuracy stability arrivals plan_validation layer_cost side_by_side
         pml_stability pml_criterion)
    add_executable(dlm_${prog} perf/${prog}.cpp)
    target_link_libraries(dlm_${prog} PRIVATE dlm_run dlm_verify)
    target_compile_options(dlm_${prog} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
  endforeach()
  # Research scans that measure as tests/ does, through its shared headers
  # (tests/pml_reflection.hpp, tests/pml_decay.hpp, tests/normal_incidence.hpp).
  foreach(prog pml_echo pml_decay absorbing_strength)
    add_executable(dlm_${prog} perf/${prog}.cpp)
    target_include_directories(dlm_${prog} PRIVATE tests)
    target_link_libraries(dlm_${prog} PRIVATE dlm_run dlm_verify)
    target_compile_options(dlm_${prog} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
  endforeach()
endif()
