#!/usr/bin/env bash
# The performance-portability table: both kernel families (engine/kernel_family.hpp)
# on Serial, OpenMP 1 thread and OpenMP 2 threads, every medium, float and
# double, at one size. Writes perf/portability.csv and the table between the
# markers in perf/RESULTS.md (perf/table_portability.py). A GPU's rows come
# from perf/gpu/run.sh (its bench CSV is appended with --gpu-csv FILE).
#   perf/run_portability.sh [--sizes 96] [--steps 5] [--reps 5] [--gpu-csv FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
gpu_csv=
args=()
while [[ $# -gt 0 ]]; do
  if [[ $1 == --gpu-csv ]]; then
    gpu_csv=$2
    shift 2
  else
    args+=("$1")
    shift
  fi
done
[[ ${#args[@]} -eq 0 ]] && args=(--sizes 96 --steps 5 --reps 5)
perf/build_perf.sh build dlm_bench
csv=perf/portability.csv
echo "space,threads,scalar,representation,kernel,n,sites,mlups,bytes_per_update,flops_per_update,stream_gbs,peak_gflops,mlups_min,mlups_max,family" >"$csv"
OMP_PROC_BIND=false OMP_NUM_THREADS=1 build/dlm_bench --space serial --kernel both --csv "$csv" "${args[@]}"
for t in 1 2; do
  OMP_PROC_BIND=false OMP_NUM_THREADS=$t build/dlm_bench --kernel both --csv "$csv" "${args[@]}"
done
[[ -n $gpu_csv ]] && tail -n +2 "$gpu_csv" >>"$csv"
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/table_portability.py "$csv" perf/RESULTS.md "perf/run_portability.sh ${args[*]}"
