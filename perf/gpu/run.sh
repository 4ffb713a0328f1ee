#!/usr/bin/env bash
# Runs the GPU pack made by perf/gpu/build.sh on a GPU machine (no network, no
# Debian libraries but the pack's) in at most ~8 minutes, and writes into $OUT:
#   device.txt, info.txt     nvidia-smi -L (when there is one), dlm info
#   copy_bw.txt              the device's copy bandwidth (dlm_copy_bw)
#   tests.log                dlm_tests (Cuda and Serial backends), with durations
#   cli.log                  the command-line checks ctest runs (kill -9, signal)
#   bench_*.log, bench.csv   dlm_bench, uniform and scaled media, 128^3 and 256^3
#   paper.log, paper/        the paper example at its full size (320^3)
#   pml.log, pml/            the PML example at 100^3 (the PML's passes on the GPU)
#   gpu_table.csv, gpu_table.md   MLUPS, % of copy bandwidth, wall time
#   steps.csv                each step's exit status and wall time
#
#   perf/gpu/run.sh [PACK]       PACK: default build-cuda-h90/pack
#   DRY_RUN=1 perf/gpu/run.sh    print the commands; check the pack's libraries
#
# Environment: OUT (default out/gpu), DLM_GPU_BUDGET_S (default 450: the sum of
# all steps' time limits is cut to it). Nothing in CI depends on this script.
set -uo pipefail
cd "$(dirname "$0")/../.." || exit 1
root=$(pwd)
PACK=$(realpath "${1:-${DLM_GPU_PACK:-build-cuda-h90/pack}}")
OUT=${OUT:-$root/out/gpu}
DRY_RUN=${DRY_RUN:-0}
BUDGET=${DLM_GPU_BUDGET_S:-450}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
export LD_LIBRARY_PATH=$PACK/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
export OMP_PROC_BIND=false
BIN=$PACK/bin
deadline=$((SECONDS + BUDGET))
echo "step,status,wall_s" >"$OUT/steps.csv"

# step NAME LIMIT_S LOG CMD...: runs CMD with its output in $OUT/LOG, killed
# after LIMIT_S seconds or at the overall deadline, whichever comes first.
step() {
  local name=$1 limit=$2 log=$3
  shift 3
  local left=$((deadline - SECONDS))
  ((limit > left)) && limit=$left
  if [[ $DRY_RUN == 1 ]]; then
    printf '[dry-run] %s (limit %d s) > %s:' "$name" "$limit" "$log"
    printf ' %q' "$@"
    echo
    return 0
  fi
  if ((limit < 5)); then
    echo "$name: skipped, the time budget is spent" | tee -a "$OUT/$log"
    echo "$name,skipped,0" >>"$OUT/steps.csv"
    return 1
  fi
  local t0 rc
  t0=$(date +%s.%N)
  timeout -k 10 "$limit" "$@" >>"$OUT/$log" 2>&1
  rc=$?
  local wall
  wall=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  echo "$name,$rc,$wall" >>"$OUT/steps.csv"
  echo "$name: exit $rc in $wall s (log: $log)"
  return $rc
}

# --- the pack must resolve from its own lib/ --------------------------------
system_lib='^(linux-vdso|ld-linux-x86-64|libc|libm|libpthread|libdl|librt|libresolv|libutil|libanl|libcuda)\.so'
bad=0
for p in "$BIN"/*; do
  while read -r name path; do
    if [[ $path == not ]]; then
      [[ $name =~ $system_lib ]] || { echo "unresolved: $name (needed by $p)"; bad=1; }
    elif [[ ! $name =~ $system_lib && $path != "$PACK/lib/"* ]]; then
      echo "not from the pack: $name -> $path (needed by $p)"
      bad=1
    fi
  done < <(ldd "$p" 2>/dev/null | awk '$2 == "=>" {print $1, $3}')
done
[[ $bad -eq 0 ]] && echo "pack: every library of $BIN resolves from $PACK/lib or the system's glibc/libcuda"
if [[ $DRY_RUN == 1 ]]; then
  echo "[dry-run] LD_LIBRARY_PATH=$LD_LIBRARY_PATH"
  for p in "$BIN"/*; do
    echo "[dry-run] ldd $(basename "$p"):"
    ldd "$p" | sed 's/^/    /'
  done
fi

# The tests read inputs/ and scripts/ from the source folder they were built
# in; where the GPU machine lacks that path, it points at the pack's copy.
src_dir=$(sed -n 's/^source_dir=//p' "$PACK/MANIFEST")
if [[ -n $src_dir && ! -e $src_dir && $DRY_RUN != 1 ]]; then
  mkdir -p "$(dirname "$src_dir")" && ln -s "$PACK/src" "$src_dir" ||
    echo "warning: cannot link $src_dir to the pack's sources; tests that read inputs/ fail"
fi

cores=$(nproc)
export OMP_NUM_THREADS=$cores
{
  cat "$PACK/MANIFEST"
  echo "host_cores=$cores"
  command -v nvidia-smi >/dev/null && nvidia-smi -L
  command -v nvidia-smi >/dev/null &&
    nvidia-smi --query-gpu=name,memory.total,clocks.max.memory,driver_version --format=csv
} >"$OUT/device.txt" 2>&1

step info 20 info.txt "$BIN/dlm" info
step copy_bw 40 copy_bw.txt "$BIN/dlm_copy_bw" 1024 20
step tests 200 tests.log "$BIN/dlm_tests" --durations yes
step cli_kill9 30 cli.log bash "$PACK/src/tests/kill_run.sh" "$BIN/dlm" "$PACK/src/inputs/homogeneous_iso.toml"
step cli_signal 30 cli.log bash "$PACK/src/tests/signal_restart.sh" "$BIN/dlm" "$PACK/src/inputs/homogeneous_iso.toml"

# dlm_bench: float and double (it runs both), both kernel families where the
# space has both (Cuda: the portable kernels only). One run per size and
# medium, so each row has its own wall time.
rm -f "$OUT/bench.csv"
for n in 128 256; do
  for m in uniform scaled; do
    step "bench_${m}_$n" 60 "bench_${m}_$n.log" \
      "$BIN/dlm_bench" --sizes "$n" --media "$m" --kernel both --steps 20 --reps 5 --csv "$OUT/bench.csv"
  done
done

# The paper example at its full size (inputs/paper_example.toml says how).
paper=$OUT/paper
mkdir -p "$paper"
step paper 150 paper.log "$BIN/dlm" run "$PACK/src/inputs/paper_example.toml" \
  --set "grid.points=[320,320,320]" --set "source.0.position=[800.0,800.0,800.0]" \
  --set "snapshots.through=[800.0,800.0,800.0]" --set "output.folder=\"$paper\""

# The PML's passes on the GPU: the PML example at 100^3 (its log says
# "absorbing layers: PML" and the rate; a fallback would say "sponge").
pml=$OUT/pml
mkdir -p "$pml"
step pml_box 60 pml.log "$BIN/dlm" run "$PACK/src/inputs/pml_box.toml" \
  --set "grid.extent=[495.0,495.0,495.0]" --set "output.folder=\"$pml\""

[[ $DRY_RUN == 1 ]] && exit 0

# --- the table ---------------------------------------------------------------
# Bytes per particle update: dlm_bench's minimum-traffic model (its CSV has
# them); for the paper run the same model for its medium (float: scaled
# gather 11 words, uniform stencil 9).
copy=$(awk '$1 == "copy_gbs" {print $2}' "$OUT/copy_bw.txt" 2>/dev/null)
copy=${copy:-0}
{
  echo "case,space,scalar,medium,kernel,family,n,sites,mlups,bytes_per_update,gbs,pct_copy_bw,wall_s"
  # bench.csv: space,threads,scalar,rep,kernel,n,sites,mlups,bytes,flops,bw,gflops,min,max,family
  if [[ -f $OUT/bench.csv ]]; then
    awk -F, -v copy="$copy" -v steps="$OUT/steps.csv" '
      BEGIN { while ((getline l < steps) > 0) { split(l, s, ","); wall[s[1]] = s[3] } }
      { gbs = $8 * $9 / 1e3
        printf "bench,%s,%s,%s,%s,%s,%d,%d,%.1f,%g,%.1f,%.1f,%s\n", $1, $3, $4, $5, $15, $6, $7,
          $8, $9, gbs, (copy > 0 ? 100 * gbs / copy : 0), wall["bench_" $4 "_" $6] }' "$OUT/bench.csv"
  fi
  # dlm run: its representation line, the last progress line's rate, the run's wall time.
  if [[ -f $OUT/paper.log ]]; then
    awk -v copy="$copy" -v steps="$OUT/steps.csv" -v logf="$OUT/paper.log" '
      BEGIN {
        while ((getline l < steps) > 0) { split(l, s, ","); wall[s[1]] = s[3] }
        rep = "?"; kernel = "?"; family = "?"; space = "?"; scalar = "float"; sites = ""; rate = 0
        while ((getline l < logf) > 0) {
          if (l ~ /^representation: /) {
            split(l, f, /[ (),]+/)
            rep = f[2]; kernel = f[3]; family = f[5]
            for (i = 1; i in f; i++) {
              if (f[i] == "particles") sites = f[i - 1]
              if (f[i] == "on") { space = f[i + 1]; scalar = f[i + 2] }
            }
          }
          if (match(l, /\([0-9.]+ M particle updates\/s\)/)) {
            t = substr(l, RSTART + 1); sub(/ M particle.*/, "", t); rate = t }
        }
        # Words per update of perf/bench.cpp: stencil 9, scaled gather 11.
        w = (kernel == "stencil" ? 9 : (rep == "scaled" ? 11 : (rep == "full" ? 31 : 9)))
        b = w * (scalar == "double" ? 8 : 4) + (rep == "indexed" && kernel != "stencil")
        gbs = rate * b / 1e3
        printf "paper_example_320,%s,%s,%s,%s,%s,320,%s,%.1f,%d,%.1f,%.1f,%s\n", space, scalar,
          rep, kernel, family, sites, rate, b, gbs, (copy > 0 ? 100 * gbs / copy : 0), wall["paper"] }'
  fi
} >"$OUT/gpu_table.csv"

{
  echo "# dlm on the GPU"
  echo
  echo "Device: $(grep -m1 '^GPU' "$OUT/device.txt" || echo unknown); pack: $(grep '^git=' "$PACK/MANIFEST")."
  echo "Copy bandwidth (dlm_copy_bw, float, 1 GiB arrays, fastest of 20): ${copy} GB/s."
  echo "Tests (dlm_tests, Cuda and Serial): $(grep -E '^(All tests passed|test cases:)' "$OUT/tests.log" | tail -n1 || echo 'see tests.log')."
  echo
  echo "| case | scalar | medium | kernel | n^3 | MLUPS | bytes/update | GB/s | % of copy BW | wall s |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  awk -F, 'NR > 1 { printf "| %s | %s | %s | %s (%s) | %s | %s | %s | %s | %s | %s |\n",
    $1, $3, $4, $5, $6, $7, $9, $10, $11, $12, $13 }' "$OUT/gpu_table.csv"
  echo
  echo "Wall s: the whole dlm_bench run of that size and medium (float and double, setup"
  echo "included) or the whole dlm run (medium set-up, 800 steps, output). GB/s: MLUPS times"
  echo "the minimum bytes per update (perf/bench.cpp's model), against the copy bandwidth."
} >"$OUT/gpu_table.md"
cat "$OUT/gpu_table.md"
