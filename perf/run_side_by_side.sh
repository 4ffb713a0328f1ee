#!/bin/bash
# Issue 33's side-by-side problem (perf/side_by_side.cpp) at h = 5, 4, 3, 2.5
# and 2 m, with the layers a scene without [boundary] gets, the 30-site
# sponge, the interior alone (periodic, the cost baseline) and, at h = 5
# and 4, the echo-free box; one pass, 2 threads (perf/RESULTS.md, "The
# octahedral PML"). Usage, from the repository root:
#   perf/run_side_by_side.sh [BUILD_DIR] [spacings] [layers] [dt fraction, default planned]
# (planned: the dt a scene of this problem without time.dt gets, plan_time_step).
set -euo pipefail
B=${1:-build}
perf/build_perf.sh "$B" dlm_side_by_side >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
"$B"/dlm_side_by_side --spacings "${2:-5,4,3,2.5,2}" --layers "${3:-periodic,default,sponge:30}" \
  --dt-fraction "${4:-planned}" --csv perf/side_by_side.csv | tee perf/side_by_side.log
