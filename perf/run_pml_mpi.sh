#!/bin/bash
# The PML box (inputs/pml_box.toml, 62^3, 12-site layers on every face) and the
# same box with a 12-site sponge, each on 1 rank x 1 thread, 1 rank x 2 threads
# and 2 ranks x 1 thread, twice, in one pass (perf/RESULTS.md, "The PML on
# many processes"). Usage, from the repository root: perf/run_pml_mpi.sh [BUILD_DIR]
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_PROC_BIND=false
export KOKKOS_DISABLE_WARNINGS=1
D=${1:-build}/dlm
S=inputs/pml_box.toml
OUT=${TMPDIR:-/tmp}/dlm_pml_mpi
mkdir -p "$OUT"
for pass in 1 2; do
  for absorber in pml sponge; do
    for cfg in "1 1" "1 2" "2 1"; do
      set -- $cfg
      cmd="$D"
      [ "$1" = 1 ] || cmd="mpirun -np $1 --bind-to none -x OMP_NUM_THREADS=1 $D"
      log="$OUT/log_${absorber}_$1_$2.txt"
      t0=$(date +%s.%N)
      OMP_NUM_THREADS=$2 $cmd run $S --set "output.folder=\"$OUT/out\"" \
        --set "boundary.absorber=\"$absorber\"" --set "boundary.thickness=12" >"$log" 2>&1
      t1=$(date +%s.%N)
      echo "pass $pass $absorber ranks $1 threads $2: $(echo "$t1 - $t0" | bc) s wall;" \
        "$(grep -o '[0-9.]* M particle updates/s' "$log" | tail -1);" \
        "$(grep -o 'absorbing layers: [a-zA-Z]*' "$log")"
    done
  done
done
