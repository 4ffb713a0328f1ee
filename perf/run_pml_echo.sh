#!/bin/bash
# The absorbing layers' echo per angle, wave and points per wavelength
# (perf/pml_echo.cpp; perf/RESULTS.md's reflection tables). Usage, from the
# repository root:
#   perf/run_pml_echo.sh [BUILD_DIR] [dlm_pml_echo arguments...]
# e.g. perf/run_pml_echo.sh build --medium 4 --variant T=30 --cells P10s,SH10s,PSV10s
# Without arguments: issue 14's table, the default PML and the sponge over
# its 12 sites, isotropic, all 18 cells. The log is perf/pml_echo.log.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
shift || true
perf/build_perf.sh "$B" dlm_pml_echo >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
{
  echo "# perf/run_pml_echo.sh $*: $(date -u +%Y-%m-%dT%H:%MZ), $(git rev-parse --short HEAD)," \
    "OMP_NUM_THREADS=$OMP_NUM_THREADS, $(nproc) cores"
  "$B"/dlm_pml_echo "$@"
} | tee perf/pml_echo.log
