#!/usr/bin/env bash
# Regenerates perf/results.csv, perf/mlups.png and the table in perf/RESULTS.md.
#   perf/run_bench.sh [--sizes 64,128,256] [--steps 5] [--reps 5]
# Builds build/dlm_bench first (perf/build_perf.sh; scripts/setup.sh makes build/).
set -euo pipefail
cd "$(dirname "$0")/.."
perf/build_perf.sh build dlm_bench
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--sizes 64,128,256 --steps 5 --reps 5)
csv=perf/results.csv
echo "space,threads,scalar,representation,kernel,n,sites,mlups,bytes_per_update,flops_per_update,stream_gbs,peak_gflops,mlups_min,mlups_max,family" >"$csv"
log=perf/bench.log
: >"$log"
OMP_PROC_BIND=false OMP_NUM_THREADS=1 build/dlm_bench --space serial --csv "$csv" "${args[@]}" | tee -a "$log"
for t in 1 2; do
  OMP_PROC_BIND=false OMP_NUM_THREADS=$t build/dlm_bench --csv "$csv" "${args[@]}" | tee -a "$log"
done
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/plot_bench.py "$csv" perf/mlups.png perf/RESULTS.md \
  "perf/run_bench.sh ${args[*]}"
