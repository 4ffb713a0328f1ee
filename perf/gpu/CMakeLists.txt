# dlm_copy_bw alone, against the same Kokkos as the GPU build of dlm
# (perf/gpu/build.sh configures it with -DKokkos_ROOT and that Kokkos' nvcc_wrapper).
cmake_minimum_required(VERSION 3.16)
project(dlm_copy_bw LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
find_package(Kokkos 4 CONFIG REQUIRED NO_SYSTEM_ENVIRONMENT_PATH NO_CMAKE_SYSTEM_PATH)
add_executable(dlm_copy_bw copy_bw.cpp)
target_link_libraries(dlm_copy_bw PRIVATE Kokkos::kokkos)
target_compile_options(dlm_copy_bw PRIVATE -Wall -Wextra)
