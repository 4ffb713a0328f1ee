#!/bin/bash
# What one free surface costs: issue 14's scene (uniform isotropic medium, 220 x
# 100 x 100 points at a = 5 m, 20-site sponge layers), with and without
# boundary.free_surface, twice each, alternating, in one pass (perf/RESULTS.md,
# "What a free surface costs"). Usage, from the repository root:
# perf/run_free_surface.sh [BUILD_DIR]
export OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
D=${1:-build}/dlm
S=inputs/homogeneous_iso.toml
OUT=${TMPDIR:-/tmp}/dlm_free_surface
mkdir -p "$OUT"
for pass in 1 2; do
  for surface in false true; do
    log="$OUT/log_${surface}.txt"
    t0=$(date +%s.%N)
    $D run $S --set "output.folder=\"$OUT/out\"" --set "grid.extent=[1095.0, 495.0, 495.0]" \
      --set "source.0.position=[300.0, 250.0, 100.0]" --set "time.duration=0.55" \
      --set "receiver.0.position=[400.0, 250.0, 100.0]" --set "receiver.1.position=[500.0, 250.0, 100.0]" \
      --set "receiver.2.position=[300.0, 250.0, 200.0]" --set "boundary.thickness=20" \
      --set "boundary.free_surface=$surface" >"$log" 2>&1
    t1=$(date +%s.%N)
    echo "pass $pass free_surface $surface: $(echo "$t1 - $t0" | bc) s wall;" \
      "$(grep -o '[0-9]* steps' "$log" | head -1);" \
      "$(grep -o '[0-9.]* M particle updates/s' "$log" | tail -1)"
  done
done
