find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_executable(dlm_tests
  test_main.cpp
  test_kokkos_backends.cpp
  test_lattice.cpp
  test_stiffness.cpp
  test_certificate.cpp
  test_scene.cpp
  test_output.cpp
  test_engine.cpp
  test_boundary.cpp
  test_run.cpp)
target_link_libraries(dlm_tests PRIVATE dlm_engine Catch2::Catch2)
target_compile_options(dlm_tests PRIVATE -Wall -Wextra)
target_compile_definitions(dlm_tests PRIVATE DLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Every test case becomes its own ctest entry; OpenMP runs on the machine's cores.
catch_discover_tests(dlm_tests
  PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false;OMP_NUM_THREADS=2")
