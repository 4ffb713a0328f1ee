#!/bin/bash
# The octahedral PML over 100 000 steps (perf/pml_stability.cpp; perf/RESULTS.md,
# "The octahedral PML"). Usage, from the repository root:
#   perf/run_pml_stability.sh [BUILD_DIR] [n] [T] [steps] [dt fractions] [every] [medium] [ratio]
# medium: iso (default) | igel | igel-paper | vti0 | vti30 | vti60; ratio: the multi-axial
# ratio, or "auto" (what the engine chooses from the medium). The log is
# perf/pml_stability.log for the isotropic medium, perf/pml_stability_<medium>.log otherwise.
set -euo pipefail
B=${1:-build}
medium=${7:-iso}
perf/build_perf.sh "$B" dlm_pml_stability >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
log=perf/pml_stability.log
[[ $medium == iso ]] || log=perf/pml_stability_$medium.log
"$B"/dlm_pml_stability "${2:-40}" "${3:-12}" "${4:-100000}" "${5:-0.5,0.9}" "${6:-10000}" \
  "$medium" "${8:-0}" | tee "$log"
