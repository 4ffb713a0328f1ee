#!/usr/bin/env bash
# The isotropic Stokes series with the domain sized as a user would (the
# receivers' box plus 4 sites, then the layers), once per absorber, in one
# pass: perf/time_to_misfit.csv, perf/time_to_misfit.png and the table in
# perf/RESULTS.md ("Time to a misfit: the PML against the sponge").
#   perf/run_time_to_misfit.sh [--absorbers sponge:30,sponge:60,pml:12 --spacings 10,8.5,6,5,4,3,2.5]
set -euo pipefail
cd "$(dirname "$0")/.."
perf/build_perf.sh build dlm_accuracy
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--absorbers sponge:30,sponge:60,pml:12 --spacings 10,8.5,6,5,4,3,2.5)
OMP_PROC_BIND=false OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} \
  build/dlm_accuracy --csv perf/time_to_misfit.csv "${args[@]}" | tee perf/time_to_misfit.log
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/plot_time_to_misfit.py perf/time_to_misfit.csv perf/time_to_misfit.png perf/RESULTS.md \
  "perf/run_time_to_misfit.sh ${args[*]}" \
  "machine: $cpu, $(nproc) cores, OpenMP $(nproc) threads, float; build Release -O3 -march=native -mno-avx512f, GCC 12, Kokkos 3.4.01; commit $(git rev-parse --short HEAD); date $(date -u +%F)"
