#!/bin/bash
# The octahedral PML over 100 000 steps at 0.5 and 0.9 dt_max (perf/pml_stability.cpp;
# perf/RESULTS.md, "The octahedral PML"). Usage, from the repository root:
#   perf/run_pml_stability.sh [BUILD_DIR] [n] [T] [steps] [dt fractions] [every]
set -euo pipefail
B=${1:-build}
perf/build_perf.sh "$B" dlm_pml_stability >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
"$B"/dlm_pml_stability "${2:-40}" "${3:-12}" "${4:-100000}" "${5:-0.5,0.9}" "${6:-10000}" |
  tee perf/pml_stability.log
