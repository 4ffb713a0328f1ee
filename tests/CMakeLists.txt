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
  test_portable.cpp
  test_boundary.cpp
  test_run.cpp
  test_accuracy.cpp
  test_checkpoint.cpp
  test_continuum.cpp
  test_arrivals.cpp
  test_plan.cpp
  test_operator_limit.cpp
  test_cell_media.cpp)
# The C-PML runs on host spaces only (engine/perfectly_matched.hpp).
if(NOT Kokkos_ENABLE_CUDA)
  target_sources(dlm_tests PRIVATE test_pml.cpp)
endif()
target_link_libraries(dlm_tests PRIVATE dlm_run dlm_verify Catch2::Catch2)
target_compile_options(dlm_tests PRIVATE -Wall -Wextra)
target_compile_definitions(dlm_tests PRIVATE DLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Every test case becomes its own ctest entry; OpenMP runs on the machine's
# cores. ctest -j2 runs two of them at once on a 2-core runner, and libgomp's
# idle threads spin for a while (GOMP_SPINCOUNT, 300000 by default) before they
# sleep, taking the other case's core. Measured on the idle 2-core host: two
# Lamb runs (a = 10 m) side by side took 16.9 s by default, 14.2 s with
# OMP_WAIT_POLICY=passive and 14.3 s with GOMP_SPINCOUNT=20000; the energy case
# (10^4 small steps) alone 0.78 s, 4.0 s and 0.82 s. So: a short spin.
# The long physics convergence cases carry [slow] and the ctest label `slow`:
# .ci/run's second pass (Kokkos 4) leaves them out, as they check physics, not
# the backend, and run in the first pass.
set(DLM_TEST_ENV "OMP_PROC_BIND=false;OMP_NUM_THREADS=2;GOMP_SPINCOUNT=20000")
catch_discover_tests(dlm_tests TEST_SPEC "~[.]~[slow]" PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}")
# COST: ctest -j starts the long cases first, so they do not run alone at the end.
catch_discover_tests(dlm_tests TEST_SPEC "[slow]" PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}"
  LABELS slow COST 1000)

# Command-line checks.
if(Kokkos_ENABLE_OPENMP AND NOT Kokkos_ENABLE_CUDA)
  add_test(NAME cli_info_reports_openmp COMMAND dlm info)
  set_tests_properties(cli_info_reports_openmp PROPERTIES
    ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false"
    PASS_REGULAR_EXPRESSION "default execution space: OpenMP\nconcurrency: 2")
endif()
find_program(DLM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DLM_PYTHON)
  add_test(NAME cli_medium_json COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_medium_json.py
    $<TARGET_FILE:dlm>)
endif()
if(DLM_PYTHON)
  add_test(NAME cli_plan COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_plan.py
    $<TARGET_FILE:dlm> ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml)
  set_tests_properties(cli_plan PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}")
endif()
# SEG-Y: files written by dlm read back with segyio, files written by segyio
# read by dlm (python3-segyio, python3-h5py).
if(DLM_PYTHON)
  add_test(NAME segy_output COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/segy_output.py
    $<TARGET_FILE:dlm>)
  add_test(NAME segy_model COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/segy_model.py
    $<TARGET_FILE:dlm>)
  set_tests_properties(segy_output segy_model PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}")
endif()
add_test(NAME kill9_leaves_no_complete_file
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_run.sh $<TARGET_FILE:dlm>
    ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml)
add_test(NAME signal_writes_checkpoint
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/signal_restart.sh $<TARGET_FILE:dlm>
    ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml)
set_tests_properties(kill9_leaves_no_complete_file signal_writes_checkpoint PROPERTIES
  ENVIRONMENT "${DLM_TEST_ENV}")
