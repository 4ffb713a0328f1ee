#!/usr/bin/env bash
# The per-cell TTI scene (inputs/tti_fold.toml, model inputs/tti_fold_model.h5
# from scripts/make_tti_model.py): runs it and draws the nine-panel figure
# out/tti_fold_t0.100s.png.
#   scripts/tti_example.sh [extra dlm run arguments, e.g. --set ...]
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} OMP_PROC_BIND=${OMP_PROC_BIND:-false}
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
build/dlm run inputs/tti_fold.toml "$@"
$PY scripts/plot_snapshots.py out/tti_fold.h5 --time-index 0 -o out/tti_fold_t0.100s.png
echo "figure: out/tti_fold_t0.100s.png"
