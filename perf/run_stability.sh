#!/usr/bin/env bash
# Regenerates perf/stability.csv, perf/stability.log and the stability tables in perf/RESULTS.md.
#   [DLM_BUILD=build-a] perf/run_stability.sh [--groups dt,poisson,aniso,contrast,drift,precision]
# About 10 minutes on 2 cores (OMP_NUM_THREADS=2).
#   perf/run_stability.sh --groups margin
# runs the planned time step's margin alone (about 20 minutes at OMP_NUM_THREADS=1) into its own
# perf/stability_margin.csv, .log and RESULTS.md table, leaving the other
# groups' results as they are.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${DLM_BUILD:-build}
args=("$@")
stem=perf/stability
for ((i = 0; i + 1 < ${#args[@]}; ++i)); do
  if [[ ${args[i]} == --groups && ,${args[i + 1]}, == *,margin,* ]]; then
    if [[ ${args[i + 1]} != margin ]]; then
      echo "perf/run_stability.sh: --groups: '${args[i + 1]}'; allowed: margin alone, or groups" \
        "of dt,poisson,aniso,contrast,drift,precision" >&2
      exit 2
    fi
    stem=perf/stability_margin
  fi
done
perf/build_perf.sh "$build" dlm_stability
threads=${OMP_NUM_THREADS:-$(nproc)}
start=$(date +%s)
OMP_PROC_BIND=false OMP_NUM_THREADS=$threads \
  "$build/dlm_stability" --csv "$stem.csv" "${args[@]}" | tee "$stem.log"
wall=$(($(date +%s) - start))
echo "# wall time ${wall} s" | tee -a "$stem.log"
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')
command="perf/run_stability.sh${args[*]:+ ${args[*]}}"
[[ -n ${DLM_BUILD:-} ]] && command="DLM_BUILD=$DLM_BUILD $command"
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/table_stability.py "$stem.csv" perf/RESULTS.md "$command" \
  "machine: $cpu, $(nproc --all) cores, OpenMP $threads threads; build Release -O3 -march=native -mno-avx512f, GCC 12, Kokkos 3.4.01 OpenMP; commit $(git rev-parse --short HEAD); date $(date -u +%F); wall time ${wall} s"
