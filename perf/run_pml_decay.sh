#!/bin/bash
# The PML's long stability runs (perf/pml_decay.cpp; perf/RESULTS.md's
# stability entries). Usage, from the repository root:
#   perf/run_pml_decay.sh [BUILD_DIR] [dlm_pml_decay arguments...]
# e.g. perf/run_pml_decay.sh build --box 40,12 --variant alpha=0.1,sponge=1,smpml=1 \
#        --steps 100000 --media 4 --surface --trace
# Without arguments: the default layer, 100 000 steps (issue 14's length),
# the five media, layers on every face. The log is perf/pml_decay.log.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
shift || true
[[ $# -gt 0 ]] || set -- --steps 100000
perf/build_perf.sh "$B" dlm_pml_decay >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
{
  echo "# perf/run_pml_decay.sh $*: $(date -u +%Y-%m-%dT%H:%MZ), $(git rev-parse --short HEAD)," \
    "OMP_NUM_THREADS=$OMP_NUM_THREADS, $(nproc) cores"
  "$B"/dlm_pml_decay "$@"
} | tee perf/pml_decay.log
