#!/usr/bin/env bash
# The main job: the paper's example (inputs/paper_example.toml) and its figure.
#   scripts/paper_example.sh [extra dlm run arguments, e.g. --set ...]
# Writes out/paper_example.h5 (+ .xdmf for ParaView) and the nine-panel
# figures out/paper_example_t0.080s.png and out/paper_example_t0.160s.png.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} OMP_PROC_BIND=${OMP_PROC_BIND:-false}
build/dlm run inputs/paper_example.toml "$@"
# Debian's python3 carries h5py and matplotlib.
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
$PY scripts/plot_snapshots.py out/paper_example.h5 --time-index 0 -o out/paper_example_t0.080s.png
$PY scripts/plot_snapshots.py out/paper_example.h5 --time-index 1 -o out/paper_example_t0.160s.png
echo "figures: out/paper_example_t0.080s.png out/paper_example_t0.160s.png"
