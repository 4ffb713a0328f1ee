# Included before project(): what the user asked of Kokkos, read before
# find_package(Kokkos) can overwrite it (Kokkos' config only ever sets
# Kokkos_ENABLE_<backend> ON, so a -DKokkos_ENABLE_CUDA=ON would otherwise
# survive finding a CPU-only Kokkos).
#
#   -DKokkos_ENABLE_CUDA=ON -DKokkos_ARCH_HOPPER90=ON asks for a CUDA build. dlm
#   then takes a CUDA Kokkos from Kokkos_ROOT, or else from DLM_KOKKOS_PREFIX,
#   whose default becomes .deps/kokkos-4.6-cuda-<arch> (scripts/bootstrap-kokkos.sh
#   with DLM_KOKKOS_CUDA=ON builds it), compiles with that Kokkos' nvcc_wrapper
#   and requires the Cuda backend. A Kokkos without CUDA stops the configure
#   with the command that builds one, before any compiler is chosen, so that
#   the next configure of the same folder picks nvcc_wrapper.

set(DLM_CUDA_REQUESTED OFF)
if(Kokkos_ENABLE_CUDA)
  set(DLM_CUDA_REQUESTED ON)
endif()
set(DLM_GPU_ARCH_REQUESTED)
get_cmake_property(_dlm_cache_vars CACHE_VARIABLES)
foreach(_dlm_var IN LISTS _dlm_cache_vars)
  if(_dlm_var MATCHES "^Kokkos_ARCH_((KEPLER|MAXWELL|PASCAL|VOLTA|TURING|AMPERE|ADA|HOPPER|BLACKWELL)[0-9]+)$"
     AND ${_dlm_var} AND NOT DLM_GPU_ARCH_REQUESTED)
    set(DLM_GPU_ARCH_REQUESTED ${CMAKE_MATCH_1})
  endif()
endforeach()

# The command that builds the CUDA Kokkos this configure asks for. The Kokkos 4
# release archives are named where a development checkout has them.
function(dlm_cuda_kokkos_hint out prefix)
  set(arch "${DLM_GPU_ARCH_REQUESTED}")
  if(NOT arch)
    set(arch HOPPER90)
  endif()
  set(deps "${CMAKE_CURRENT_SOURCE_DIR}/../shared/deps")
  set(k "/path/to/kokkos-4.6.01.tar.gz")
  set(kk "/path/to/kokkos-kernels-4.6.02.tar.gz")
  if(EXISTS "${deps}/kokkos-4.6.01.tar.gz" AND EXISTS "${deps}/kokkos-kernels-4.6.02.tar.gz")
    get_filename_component(deps "${deps}" REALPATH)
    set(k "${deps}/kokkos-4.6.01.tar.gz")
    set(kk "${deps}/kokkos-kernels-4.6.02.tar.gz")
  endif()
  string(TOLOWER "${arch}" lower)
  set(prefix_arg)
  if(DEFINED Kokkos_ROOT OR DEFINED ENV{Kokkos_ROOT})
    set(prefix_arg " -DKokkos_ROOT=${prefix}")
  elseif(NOT prefix STREQUAL "${DLM_KOKKOS_PREFIX}"
         OR NOT prefix STREQUAL "${CMAKE_CURRENT_SOURCE_DIR}/.deps/kokkos-4.6-cuda-${lower}")
    set(prefix_arg " -DDLM_KOKKOS_PREFIX=${prefix}")
  endif()
  set(${out}
    "Build a CUDA Kokkos 4.6 for ${arch} (about 8 min on 2 cores), then configure again:\n"
    "  DLM_KOKKOS_CUDA=ON DLM_KOKKOS_ARCH=${arch} DLM_KOKKOS_OPENMP=OFF \\\n"
    "    DLM_KOKKOS_SOURCE=${k} \\\n"
    "    DLM_KOKKOS_KERNELS_SOURCE=${kk} \\\n"
    "    ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bootstrap-kokkos.sh ${prefix}\n"
    "  cmake -S ${CMAKE_CURRENT_SOURCE_DIR} -B ${CMAKE_BINARY_DIR} -DKokkos_ENABLE_CUDA=ON"
    " -DKokkos_ARCH_${arch}=ON${prefix_arg}\n"
    "(the sources are the Kokkos 4.6.01 and Kokkos Kernels 4.6.02 release archives or "
    "extracted folders), or pass a CUDA Kokkos of your own with -DKokkos_ROOT=/path/to/kokkos."
    PARENT_SCOPE)
endfunction()

# Kokkos_DEVICES and Kokkos_ARCH of the Kokkos installed under root, read from
# its config without loading it; "" when none is found there.
function(dlm_peek_kokkos root devices_out arch_out)
  set(devices "")
  set(arch "")
  file(GLOB configs "${root}/KokkosConfigCommon.cmake" "${root}/lib*/cmake/Kokkos/KokkosConfigCommon.cmake")
  if(configs)
    list(GET configs 0 config)
    file(STRINGS "${config}" lines REGEX "^ *(set|SET)\\(Kokkos_(DEVICES|ARCH) ")
    foreach(line IN LISTS lines)
      if(line MATCHES "Kokkos_DEVICES ([^)]*)\\)")
        set(devices "${CMAKE_MATCH_1}")
      elseif(line MATCHES "Kokkos_ARCH ([^)]*)\\)")
        set(arch "${CMAKE_MATCH_1}")
      endif()
    endforeach()
    if(devices STREQUAL "")
      set(devices "?")
    endif()
  endif()
  set(${devices_out} "${devices}" PARENT_SCOPE)
  set(${arch_out} "${arch}" PARENT_SCOPE)
endfunction()

set(_dlm_prefix_default "${CMAKE_CURRENT_SOURCE_DIR}/.deps/kokkos")
set(_dlm_backends_default "OpenMP;Serial")
if(DLM_CUDA_REQUESTED)
  set(_dlm_backends_default "Cuda")
  # A CUDA Kokkos' own prefix, per architecture (HOPPER90 when none is named).
  set(_dlm_arch_or_default "${DLM_GPU_ARCH_REQUESTED}")
  if(NOT _dlm_arch_or_default)
    set(_dlm_arch_or_default HOPPER90)
  endif()
  string(TOLOWER "${_dlm_arch_or_default}" _dlm_arch_lower)
  set(DLM_CUDA_PREFIX_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}/.deps/kokkos-4.6-cuda-${_dlm_arch_lower}")
  if(DLM_GPU_ARCH_REQUESTED)
    set(_dlm_prefix_default "${DLM_CUDA_PREFIX_DEFAULT}")
  elseif(NOT DEFINED Kokkos_ROOT AND NOT DEFINED ENV{Kokkos_ROOT}
         AND NOT DEFINED CACHE{DLM_KOKKOS_PREFIX})
    message(FATAL_ERROR
      "dlm: -DKokkos_ENABLE_CUDA=ON needs the GPU architecture too, e.g.\n"
      "  -DKokkos_ARCH_HOPPER90=ON   (H100, H200)\n"
      "  -DKokkos_ARCH_AMPERE80=ON   (A100)\n"
      "  -DKokkos_ARCH_AMPERE86=ON   (RTX 30xx, A40)\n"
      "or a CUDA Kokkos of your own with -DKokkos_ROOT=/path/to/kokkos.")
  endif()
endif()
set(DLM_KOKKOS_PREFIX "${_dlm_prefix_default}" CACHE PATH
    "Prefix made by scripts/bootstrap-kokkos.sh (ignored when Kokkos_ROOT is given)")
set(DLM_REQUIRE_BACKENDS "${_dlm_backends_default}" CACHE STRING
    "Kokkos backends that must be enabled (e.g. Cuda for a GPU build)")

if(DLM_CUDA_REQUESTED)
  if(DEFINED Kokkos_ROOT)
    set(_dlm_root "${Kokkos_ROOT}")
  elseif(DEFINED ENV{Kokkos_ROOT})
    set(_dlm_root "$ENV{Kokkos_ROOT}")
  else()
    set(_dlm_root "${DLM_KOKKOS_PREFIX}")
  endif()
  dlm_peek_kokkos("${_dlm_root}" _dlm_devices _dlm_arch)
  if(NOT DEFINED Kokkos_ROOT AND NOT DEFINED ENV{Kokkos_ROOT})
    # Our own prefix: stop here, before project() picks a compiler.
    if(_dlm_devices STREQUAL "")
      dlm_cuda_kokkos_hint(_dlm_hint "${DLM_KOKKOS_PREFIX}")
      message(FATAL_ERROR "dlm: -DKokkos_ENABLE_CUDA=ON, but there is no Kokkos in "
        "DLM_KOKKOS_PREFIX=${DLM_KOKKOS_PREFIX}.\n" ${_dlm_hint})
    endif()
  endif()
  if(NOT _dlm_devices STREQUAL "" AND NOT _dlm_devices STREQUAL "?")
    if(NOT "CUDA" IN_LIST _dlm_devices)
      dlm_cuda_kokkos_hint(_dlm_hint "${DLM_CUDA_PREFIX_DEFAULT}")
      message(FATAL_ERROR "dlm: -DKokkos_ENABLE_CUDA=ON, but the Kokkos in ${_dlm_root} has no "
        "CUDA backend (devices: ${_dlm_devices}); dlm does not build for the CPU instead.\n"
        ${_dlm_hint})
    endif()
    if(DLM_GPU_ARCH_REQUESTED AND NOT DLM_GPU_ARCH_REQUESTED IN_LIST _dlm_arch)
      dlm_cuda_kokkos_hint(_dlm_hint "${DLM_CUDA_PREFIX_DEFAULT}")
      message(FATAL_ERROR "dlm: -DKokkos_ARCH_${DLM_GPU_ARCH_REQUESTED}=ON, but the Kokkos in "
        "${_dlm_root} is built for ${_dlm_arch}.\n" ${_dlm_hint})
    endif()
  endif()
  # Compile with that Kokkos' nvcc_wrapper (the route the CUDA branch of
  # CMakeLists.txt is written for) unless a compiler was chosen.
  if(NOT DEFINED CMAKE_CXX_COMPILER AND NOT DEFINED ENV{CXX} AND EXISTS "${_dlm_root}/bin/nvcc_wrapper")
    set(CMAKE_CXX_COMPILER "${_dlm_root}/bin/nvcc_wrapper" CACHE FILEPATH "C++ compiler")
  endif()
endif()
