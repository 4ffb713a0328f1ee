#!/usr/bin/env bash
# Regenerates perf/accuracy.csv, perf/accuracy.png and the accuracy table in perf/RESULTS.md.
#   perf/run_accuracy.sh [--f0 20 --spacings 10,5,2.5 --igel-spacings 10,5,2.5,1.25]
set -euo pipefail
cd "$(dirname "$0")/.."
perf/build_perf.sh build dlm_accuracy
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--f0 20 --spacings 20,10,8.5,5,2.5 --igel-spacings 10,5,2.5,1.25)
OMP_PROC_BIND=false OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} \
  build/dlm_accuracy --csv perf/accuracy.csv "${args[@]}" | tee perf/accuracy.log
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/plot_accuracy.py perf/accuracy.csv perf/accuracy.png perf/RESULTS.md \
  "perf/run_accuracy.sh ${args[*]}" \
  "machine: $cpu, $(nproc) cores, OpenMP $(nproc) threads; build Release -O3 -march=native -mno-avx512f, GCC 12, Kokkos 3.4.01; commit $(git rev-parse --short HEAD); date $(date -u +%F)"
