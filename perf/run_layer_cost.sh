#!/bin/bash
# A layer site's cost against an interior site, per kernel family, in one
# pass (perf/layer_cost.cpp; perf/RESULTS.md, "The octahedral PML").
# Usage, from the repository root:
#   perf/run_layer_cost.sh [BUILD_DIR] [n] [T] [steps] [layers] [faces]
# e.g. perf/run_layer_cost.sh build 62 12 100 periodic,octahedral 000011 (z layers
# alone). With no layers or faces given the table goes to perf/layer_cost.csv too.
set -euo pipefail
B=${1:-build}
perf/build_perf.sh "$B" dlm_layer_cost >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
if [[ $# -le 4 ]]; then
  "$B"/dlm_layer_cost "${2:-62}" "${3:-12}" "${4:-100}" | tee perf/layer_cost.csv
else
  "$B"/dlm_layer_cost "$2" "$3" "$4" "$5" "${6:-111111}"
fi
