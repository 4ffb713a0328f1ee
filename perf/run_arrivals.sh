#!/usr/bin/env bash
# Regenerates perf/arrivals.csv, perf/arrivals.log, perf/arrivals.png and the
# arrivals section of perf/RESULTS.md (issue #5).
#   perf/run_arrivals.sh [dlm_arrivals options]   (default: --ppw 16 --wavelengths 5
#                                                  --directions 200 --runs 3 --scalar float)
# BUILD names the build directory holding dlm_arrivals (default build).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
perf/build_perf.sh "$BUILD" dlm_arrivals
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--ppw 16 --wavelengths 5 --directions 200 --runs 3 --scalar float)
start=$(date +%s)
OMP_PROC_BIND=false OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} \
  "$BUILD/dlm_arrivals" --csv perf/arrivals.csv "${args[@]}" | tee perf/arrivals.log
wall=$(($(date +%s) - start))
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/table_arrivals.py perf/arrivals.csv perf/arrivals.log perf/arrivals.png perf/RESULTS.md \
  "perf/run_arrivals.sh ${args[*]}" \
  "machine: $cpu, $(nproc) cores, OpenMP ${OMP_NUM_THREADS:-$(nproc)} threads; build Release -O3 -march=native -mno-avx512f, GCC 12, Kokkos 3.4.01; commit $(git rev-parse --short HEAD); date $(date -u +%F); wall ${wall} s"
