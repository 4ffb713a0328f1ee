# Finds every dependency of dlm. Kokkos and Kokkos Kernels come from the prefix
# built by scripts/bootstrap-kokkos.sh, or from a user's own install given with
# -DKokkos_ROOT=... (and -DKokkosKernels_ROOT=...), e.g. a CUDA-enabled Kokkos.
# Debian's Serial-only Trilinos Kokkos in the system paths must never be picked
# silently, hence NO_DEFAULT_PATH / no system paths below.

if(DEFINED Kokkos_ROOT OR DEFINED ENV{Kokkos_ROOT})
  find_package(Kokkos 3.4 CONFIG REQUIRED NO_SYSTEM_ENVIRONMENT_PATH NO_CMAKE_SYSTEM_PATH)
  if(NOT DEFINED KokkosKernels_ROOT AND NOT DEFINED ENV{KokkosKernels_ROOT})
    set(KokkosKernels_ROOT "${Kokkos_ROOT}")
  endif()
  find_package(KokkosKernels CONFIG NO_SYSTEM_ENVIRONMENT_PATH NO_CMAKE_SYSTEM_PATH)
else()
  find_package(Kokkos 3.4 CONFIG PATHS "${DLM_KOKKOS_PREFIX}" NO_DEFAULT_PATH)
  if(NOT Kokkos_FOUND)
    message(FATAL_ERROR
      "dlm: no Kokkos in DLM_KOKKOS_PREFIX=${DLM_KOKKOS_PREFIX}.\n"
      "  Build one with:   scripts/bootstrap-kokkos.sh ${DLM_KOKKOS_PREFIX}\n"
      "  or use your own:  cmake -DKokkos_ROOT=/path/to/kokkos ...")
  endif()
  find_package(KokkosKernels CONFIG PATHS "${DLM_KOKKOS_PREFIX}" NO_DEFAULT_PATH)
endif()
if(NOT KokkosKernels_FOUND OR NOT TARGET Kokkos::kokkoskernels)
  message(FATAL_ERROR
    "dlm: Kokkos Kernels (target Kokkos::kokkoskernels) not found next to Kokkos "
    "(${Kokkos_DIR}). Run scripts/bootstrap-kokkos.sh PREFIX, or pass "
    "-DKokkosKernels_ROOT=/path/to/kokkos-kernels.")
endif()

# The backends dlm instantiates follow the Kokkos found, not stale -D values:
# Kokkos' config sets Kokkos_ENABLE_<device> ON for its devices only.
foreach(backend SERIAL OPENMP CUDA)
  if(backend IN_LIST Kokkos_DEVICES)
    set(Kokkos_ENABLE_${backend} ON)
  else()
    set(Kokkos_ENABLE_${backend} OFF)
  endif()
endforeach()
if(DLM_CUDA_REQUESTED AND NOT Kokkos_ENABLE_CUDA)
  dlm_cuda_kokkos_hint(dlm_hint "${DLM_CUDA_PREFIX_DEFAULT}")
  message(FATAL_ERROR "dlm: -DKokkos_ENABLE_CUDA=ON, but the Kokkos in ${Kokkos_DIR} has no "
    "CUDA backend (devices: ${Kokkos_DEVICES}); dlm does not build for the CPU instead.\n"
    ${dlm_hint})
endif()

foreach(backend IN LISTS DLM_REQUIRE_BACKENDS)
  string(TOUPPER "${backend}" backend_upper)
  if(NOT Kokkos_ENABLE_${backend_upper})
    message(FATAL_ERROR
      "dlm: the Kokkos in ${Kokkos_DIR} lacks the ${backend} backend "
      "(enabled: ${Kokkos_DEVICES}). Rebuild it with -DKokkos_ENABLE_${backend_upper}=ON "
      "(scripts/bootstrap-kokkos.sh does OpenMP+Serial; DLM_KOKKOS_CUDA=ON adds Cuda), "
      "or configure dlm with -DDLM_REQUIRE_BACKENDS=\"<backends you have>\".")
  endif()
endforeach()
message(STATUS "dlm: Kokkos ${Kokkos_VERSION} from ${Kokkos_DIR}; devices: ${Kokkos_DEVICES}; arch: ${Kokkos_ARCH}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT TARGET HDF5::HDF5)
  add_library(HDF5::HDF5 INTERFACE IMPORTED)
  set_target_properties(HDF5::HDF5 PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${HDF5_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${HDF5_LIBRARIES}"
    INTERFACE_COMPILE_DEFINITIONS "${HDF5_DEFINITIONS}")
endif()
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# SEG-Y through segyio's C API (Debian: libsegyio-dev). Debian's segyio CMake
# config declares the target without naming its library file, so the header
# and library are found directly.
find_path(DLM_SEGYIO_INCLUDE_DIR segyio/segy.h)
find_library(DLM_SEGYIO_LIBRARY segyio)
if(NOT DLM_SEGYIO_INCLUDE_DIR OR NOT DLM_SEGYIO_LIBRARY)
  message(FATAL_ERROR "dlm: segyio not found (segyio/segy.h and libsegyio). On Debian: "
    "apt-get install libsegyio-dev (scripts/setup.sh installs it).")
endif()
if(NOT TARGET dlm::segyio)
  add_library(dlm::segyio UNKNOWN IMPORTED)
  set_target_properties(dlm::segyio PROPERTIES
    IMPORTED_LOCATION "${DLM_SEGYIO_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${DLM_SEGYIO_INCLUDE_DIR}")
endif()
