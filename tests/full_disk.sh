#!/usr/bin/env bash
# A full disk ends a run with one message and a non-zero exit, never a crash
# (README, "Bad input: what dlm refuses"). The output folder is a 2 MiB tmpfs
# mounted in a user and mount namespace (`unshare -rm`, no root needed):
#   1. a scene whose outputs cannot fit is refused before it steps (exit 2,
#      the message names the folder, the bytes needed and the bytes free);
#   2. a scene that fits, but whose disk is filled by another file once the
#      run has started, stops at its next write (exit 4, the message names
#      the file and the free space), keeps PREFIX.h5.partial and writes no
#      PREFIX.h5;
# both on one process and, with MPIRUN given, on 2 ranks.
#   tests/full_disk.sh DLM_BINARY SCENE [MPIRUN]
# Exits 77 (ctest: skipped) where unshare -rm or the tmpfs mount is refused.
set -u
dlm=$1
scene=$2
mpirun=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/tfs"
if ! unshare -rm sh -c "mount -t tmpfs -o size=2m tmpfs '$work/tfs'" 2>/dev/null; then
  echo "SKIP: unshare -rm with a tmpfs mount is not available here"
  exit 77
fi
cat >"$work/inner.sh" <<'INNER'
set -u
work=$1 dlm=$2 scene=$3 mpirun=$4
tfs=$work/tfs
fail=0
check() { # check CONDITION MESSAGE
  if ! eval "$1"; then echo "FAIL ($label): $2"; fail=1; fi
}
launchers=("")
if [ -n "$mpirun" ]; then
  if OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
      "$mpirun" -np 2 --oversubscribe --bind-to none true >/dev/null 2>&1; then
    launchers+=("$mpirun -np 2 --oversubscribe --bind-to none")
  else
    echo "note: mpirun does not start inside the namespace; the 2-rank cases are left out"
  fi
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
for launch in "${launchers[@]}"; do
  name=${launch:+2 ranks}
  name=${name:-1 process}
  mount -t tmpfs -o size=2m tmpfs "$tfs" || { echo "FAIL: mount"; exit 1; }
  # 1. Twenty volume snapshots of 22^3 points, 3 fields in float: 2.5 MiB.
  label="$name, too large"
  $launch "$dlm" run "$scene" --set output.folder=\"$tfs/big\" --set output.prefix=\"big\" \
    --set 'snapshots.times=[0.002,0.004,0.006,0.008,0.01,0.012,0.014,0.016,0.018,0.02,0.022,0.024,0.026,0.028,0.03,0.032,0.034,0.036,0.038,0.04]' \
    --set snapshots.volume=true >"$work/big.log" 2>&1
  rc=$?
  check '[ $rc -eq 2 ]' "exit $rc, expected 2"
  check 'grep -q "^dlm: error: output.folder: .$tfs/big. has [0-9]* bytes (2.00 MiB) free, and this run.s outputs need about [0-9]* bytes (3.0[0-9] MiB)" "$work/big.log"' \
    "no message naming the folder, the bytes free and needed"
  check '[ "$(grep -c "^dlm: " "$work/big.log")" -eq 1 ]' "not one message"
  check '! grep -q "^  step " "$work/big.log"' "it stepped before refusing"
  check '[ -z "$(ls -A "$tfs" 2>/dev/null)" ]' "files left: $(ls -R "$tfs")"
  # 2. One volume snapshot near the end of a 30 s run; the disk filled by
  # another file as soon as the output exists. (Its 105 m box echoes for 30 s:
  # accuracy.warn is raised so that the planner's warning, right for such a
  # scene, is not a second message here.)
  label="$name, disk filled during the run"
  $launch "$dlm" run "$scene" --set output.folder=\"$tfs/out\" --set output.prefix=\"full\" \
    --set time.duration=30.0 --set output.receiver_every=50 --set 'snapshots.times=[29.9]' \
    --set snapshots.volume=true --set accuracy.warn=1.0 >"$work/full.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 600); do
    [ -f "$tfs/out/full.h5.partial" ] && break
    sleep 0.05
  done
  dd if=/dev/zero of="$tfs/filler" bs=4k 2>/dev/null
  wait $pid
  rc=$?
  check '[ $rc -eq 4 ]' "exit $rc, expected 4"
  check 'grep -q "^dlm: error: output: writing .$tfs/out/full.h5.partial. failed (.*): no space left on its disk; [0-9]* bytes (0.00 MiB) free there" "$work/full.log"' \
    "no message naming the file and the free space"
  check '[ "$(grep -c "^dlm: " "$work/full.log")" -eq 1 ]' "not one message"
  check '! grep -qi "segmentation\|signal\|internal error" "$work/full.log"' "a crash"
  check '[ -f "$tfs/out/full.h5.partial" ]' "no .partial kept"
  check '[ ! -e "$tfs/out/full.h5" ]' "a full.h5 that passes for complete"
  check '[ ! -e "$tfs/out/full.h5.reserve" ]' "the reserve left behind"
  if [ -z "$launch" ] && /usr/bin/python3 -c "import h5py" 2>/dev/null; then
    # The partial file may not even open; if it does, it must say incomplete.
    check '/usr/bin/python3 -c "
import h5py, sys
try:
    f = h5py.File(\"$tfs/out/full.h5.partial\", \"r\")
except OSError:
    sys.exit(0)
sys.exit(0 if int(f.attrs.get(\"complete\", 0)) == 0 else 1)"' "the .partial says complete = 1"
  fi
  if [ $fail -ne 0 ]; then
    echo "--- $name: too large"; cat "$work/big.log"; echo "--- $name: filled"; cat "$work/full.log"
  fi
  umount "$tfs"
done
ran="1 process"
[ ${#launchers[@]} -gt 1 ] && ran="1 process and 2 ranks"
[ $fail -eq 0 ] && echo "full_disk: refused before stepping, and a filled disk ends with one message ($ran)"
exit $fail
INNER
unshare -rm bash "$work/inner.sh" "$work" "$dlm" "$scene" "$mpirun"
