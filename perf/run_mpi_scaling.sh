#!/usr/bin/env bash
# Strong and weak scaling of `mpirun -np N dlm run` on this machine
# (perf/RESULTS.md, "Scale out"): ranks x OpenMP threads on the cores there
# are, a uniform medium (stencil kernel) and the scaled thrust-fold model (row
# kernel), each run's wall time, particle update rate and rank 0's time in the
# halo exchange. Writes perf/mpi_scaling.log.
#   perf/run_mpi_scaling.sh [BUILD]     (default build/; built by scripts/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
dlm=$build/dlm
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
log=perf/mpi_scaling.log
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_PROC_BIND=false

# inputs/homogeneous_iso.toml's medium and source on a grid given by points.
cat >"$out/uniform.toml" <<'TOML'
[grid]
spacing = 5.0
points = [96, 96, 96]
[time]
duration = 0.3
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1730.0
rho = 2400.0
[[source]]
type = "force"
position = [240.0, 240.0, 240.0]
direction = [0.0, 0.0, 1.0]
amplitude = 1.0e9
f0 = 20.0
[boundary]
thickness = 10
[[receiver_line]]
name = "line"
from = [60.0, 240.0, 240.0]
to = [420.0, 240.0, 240.0]
count = 9
[output]
energy_every = 100
TOML
uniform=("$out/uniform.toml")
scaled=(inputs/paper_example.toml --set "time.duration=0.04" --set "snapshots.times=[]"
  --set "output.energy_every=100")

one() { # NAME RANKS THREADS POINTS_X SCENE...
  local name=$1 ranks=$2 threads=$3 px=$4
  shift 4
  local scene=$1
  shift
  local pts
  pts=$(printf '[%d,%d,%d]' "$px" 96 96)
  local cmd=("$dlm" run "$scene" "$@" --set "grid.points=$pts" --set "output.folder=\"$out\""
    --set "output.prefix=\"$name-$ranks-$threads-$px\"")
  # The source in the middle, the receivers along x through it.
  cmd+=(--set "source.0.position=[$((px * 5 / 2)).0,240.0,240.0]"
    --set "receiver_line.0.from=[110.0,240.0,240.0]"
    --set "receiver_line.0.to=[$((px * 5 - 110)).0,240.0,240.0]")
  if [[ $ranks -gt 1 ]]; then
    cmd=(mpirun -np "$ranks" --oversubscribe --bind-to none -x OMP_NUM_THREADS="$threads" "${cmd[@]}")
  fi
  local t0=$SECONDS text
  text=$(OMP_NUM_THREADS=$threads "${cmd[@]}" 2>&1) || { echo "$text" | tail -5; exit 1; }
  local done halo
  done=$(echo "$text" | grep -E '^done:' | sed -E 's/done: ([0-9]+) steps in ([0-9.]+) s.*/\1 \2/')
  halo=$(echo "$text" | grep -E '^halo exchange:' | sed -E 's/halo exchange: ([0-9.]+) s.*/\1/' || true)
  local steps=${done% *} wall=${done#* }
  local sites=$((px * 96 * 96 / 2))
  printf '%-8s %5d x %-7d %4dx96x96 %9d %6d %8.2f %9.1f %8s\n' "$name" "$ranks" "$threads" "$px" \
    "$sites" "$steps" "$wall" "$(awk -v s="$sites" -v n="$steps" -v w="$wall" 'BEGIN { print s * n / w / 1e6 }')" "${halo:--}" | tee -a "$log"
}

: >"$log"
echo "medium   ranks x threads  grid        particles  steps   wall_s  M_upd/s   halo_s" | tee -a "$log"
for m in uniform scaled; do
  declare -n args=$m
  # strong: one grid, the 2 cores as 1x2 and 2x1 (and 1x1 for reference)
  one "$m" 1 1 96 "${args[@]}"
  one "$m" 1 2 96 "${args[@]}"
  one "$m" 2 1 96 "${args[@]}"
  # weak: 96 x-points per rank
  one "$m" 2 1 192 "${args[@]}"
  one "$m" 1 1 192 "${args[@]}"
done
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores;" \
  "$(mpirun --version | head -1); build $(grep -E '^CMAKE_BUILD_TYPE' "$build/CMakeCache.txt" | cut -d= -f2)" \
  "-march=native, GCC $(gcc -dumpversion); commit $(git rev-parse --short HEAD); date $(date -u +%F)" | tee -a "$log"
