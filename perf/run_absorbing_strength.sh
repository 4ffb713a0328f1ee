#!/bin/bash
# The scan that chose kDefaultAbsorbingStrength: the sponge's echo at normal
# incidence per thickness, strength and points per wavelength
# (perf/absorbing_strength.cpp). Usage, from the repository root:
#   perf/run_absorbing_strength.sh [BUILD_DIR] [dlm_absorbing_strength arguments...]
# e.g. perf/run_absorbing_strength.sh build --thickness 30 --strength 10,15,20
# Without arguments: the whole scan (5 thicknesses x 10 strengths x 3 ppw).
# The log is perf/absorbing_strength.log.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
shift || true
perf/build_perf.sh "$B" dlm_absorbing_strength >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
{
  echo "# perf/run_absorbing_strength.sh $*: $(date -u +%Y-%m-%dT%H:%MZ)," \
    "$(git rev-parse --short HEAD), OMP_NUM_THREADS=$OMP_NUM_THREADS, $(nproc) cores"
  "$B"/dlm_absorbing_strength "$@"
} | tee perf/absorbing_strength.log
