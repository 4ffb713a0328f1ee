#!/usr/bin/env bash
# Same-pass A/B of two dlm_bench binaries: rounds of A and B in ABBA order
# (Serial, then the default space, OpenMP, with 2 threads), one CSV row per configuration and run, and a table
# of the median MLUPS of each side and B/A. On a noisy host, only a same-pass
# comparison means anything (perf/RESULTS.md).
#   perf/run_ab.sh A/dlm_bench B/dlm_bench [rounds] [dlm_bench options]
#   default options: --sizes 128 --steps 5 --reps 3
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1 b=$2
rounds=${3:-4}
shift 2
[[ $# -gt 0 ]] && shift
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--sizes 128 --steps 5 --reps 3)
out=${AB_CSV:-build/ab.csv}
: >"$out.a"
: >"$out.b"
for r in $(seq "$rounds"); do
  order="a b"
  [[ $((r % 2)) -eq 0 ]] && order="b a" # ABBA: neither side always runs first
  for side in $order; do
    bin=$a
    [[ $side == b ]] && bin=$b
    OMP_PROC_BIND=false OMP_NUM_THREADS=1 "$bin" --space serial --csv "$out.$side" "${args[@]}" >/dev/null
    OMP_PROC_BIND=false OMP_NUM_THREADS=2 "$bin" --space default --csv "$out.$side" "${args[@]}" >/dev/null
  done
  echo "round $r of $rounds done" >&2
done
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY perf/ab_table.py "$out.a" "$out.b"
