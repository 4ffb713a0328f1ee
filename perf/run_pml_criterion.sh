#!/bin/bash
# Which media make a matched layer over the octahedral form grow, and the least
# multi-axial ratio that holds them (perf/pml_criterion.cpp; perf/RESULTS.md,
# "The octahedral PML"). Usage, from the repository root:
#   perf/run_pml_criterion.sh [BUILD_DIR] [grid]
set -euo pipefail
B=${1:-build}
perf/build_perf.sh "$B" dlm_pml_criterion >/dev/null
"$B"/dlm_pml_criterion "${2:-32}" | tee perf/pml_criterion.log
