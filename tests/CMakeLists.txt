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
  test_engine_parts.cpp
  test_portable.cpp
  test_boundary.cpp
  test_run.cpp
  test_run_tasks.cpp
  test_accuracy.cpp
  test_checkpoint.cpp
  test_continuum.cpp
  test_arrivals.cpp
  test_plan.cpp
  test_echo.cpp
  test_operator_limit.cpp
  test_lanczos.cpp
  test_cell_media.cpp
  test_decomposition.cpp
  test_octahedral_pml.cpp
  test_faults.cpp)
# The C-PML runs on host spaces only (engine/perfectly_matched.hpp).
if(NOT Kokkos_ENABLE_CUDA)
  target_sources(dlm_tests PRIVATE test_pml.cpp)
endif()
target_link_libraries(dlm_tests PRIVATE dlm_run dlm_verify dlm_hdf5 Catch2::Catch2)
target_compile_options(dlm_tests PRIVATE -Wall -Wextra)
target_compile_definitions(dlm_tests PRIVATE DLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Every test case becomes its own ctest entry and runs OpenMP on 2 threads
# (PROCESSORS 2): under ctest -j2 on a 2-core runner two such cases side by side
# time-slice each other's threads at every kernel's barrier. Measured on the
# idle 2-core host (3.4 build): the suite took 515 s at -j2 with both slots
# shared, 324 s one case at a time; the four slow cases 627 s and 249 s.
# The long physics convergence cases carry [slow] and the ctest label `slow`:
# .ci/run's second pass (Kokkos 4) leaves them out, as they check physics, not
# the backend, and run in the first pass.
# One variable only in the discovered cases' ENVIRONMENT: catch_discover_tests
# writes a list's items as separate arguments, so a second one turned the rest
# into bogus property names and lost them (test_main.cpp sets OMP_PROC_BIND).
set(DLM_TEST_ENV "OMP_PROC_BIND=false;OMP_NUM_THREADS=2")
catch_discover_tests(dlm_tests TEST_SPEC "~[.]~[slow]" PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2"
  PROCESSORS 2)
# COST: ctest starts the long cases first.
catch_discover_tests(dlm_tests TEST_SPEC "[slow]" PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2"
  PROCESSORS 2 LABELS slow COST 1000)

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
  set_tests_properties(cli_plan PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}" PROCESSORS 2)
endif()
# The folders are layers (core < lattice < ... < run, declared in the script):
# no #include goes up, so the folder graph has no cycle.
if(DLM_PYTHON)
  add_test(NAME include_layers COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/include_layers.py
    ${PROJECT_SOURCE_DIR})
endif()
# SEG-Y: files written by dlm read back with segyio, files written by segyio
# read by dlm (python3-segyio, python3-h5py).
if(DLM_PYTHON)
  add_test(NAME segy_output COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/segy_output.py
    $<TARGET_FILE:dlm>)
  add_test(NAME segy_model COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/segy_model.py
    $<TARGET_FILE:dlm>)
  set_tests_properties(segy_output segy_model PROPERTIES ENVIRONMENT "${DLM_TEST_ENV}"
    PROCESSORS 2)
endif()
add_test(NAME kill9_leaves_no_complete_file
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_run.sh $<TARGET_FILE:dlm>
    ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml)
add_test(NAME signal_writes_checkpoint
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/signal_restart.sh $<TARGET_FILE:dlm>
    ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml)
set_tests_properties(kill9_leaves_no_complete_file signal_writes_checkpoint PROPERTIES
  ENVIRONMENT "${DLM_TEST_ENV}" PROCESSORS 2)

# MPI: `mpirun -np 2|3|4 dlm run` bit-identical to one process (label mpi).
if(DLM_ENABLE_MPI AND DLM_PYTHON)
  find_program(DLM_MPIRUN NAMES mpirun mpiexec)
  if(DLM_MPIRUN)
    add_test(NAME mpi_identity COMMAND ${DLM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_identity.py
      $<TARGET_FILE:dlm> ${DLM_MPIRUN})
    set_tests_properties(mpi_identity PROPERTIES PROCESSORS 2 LABELS mpi TIMEOUT 1500)
  endif()
endif()

# A full disk (a 2 MiB tmpfs in `unshare -rm`): refused before stepping, or
# one message and exit 4 when it fills during the run; on 2 ranks too where
# mpirun is found. Skipped (77) where user namespaces are not allowed.
set(DLM_FULL_DISK_MPIRUN "")
if(DLM_ENABLE_MPI AND DLM_MPIRUN)
  set(DLM_FULL_DISK_MPIRUN ${DLM_MPIRUN})
endif()
add_test(NAME full_disk
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/full_disk.sh $<TARGET_FILE:dlm>
    ${PROJECT_SOURCE_DIR}/inputs/homogeneous_iso.toml ${DLM_FULL_DISK_MPIRUN})
set_tests_properties(full_disk PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${DLM_TEST_ENV}"
  PROCESSORS 2)
