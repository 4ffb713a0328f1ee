#!/usr/bin/env bash
# A run killed with SIGKILL in the middle leaves no file that passes for
# complete: only PREFIX.h5.partial, whose `complete` attribute is 0.
#   tests/kill_run.sh DLM_BINARY SCENE
set -u
here=$(cd "$(dirname "$0")" && pwd)
dlm=$1
scene=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
OMP_NUM_THREADS=1 "$dlm" run "$scene" --set output.folder=\"k\" --set output.prefix=\"killed\" \
  --set time.duration=2000.0 >run.log 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [[ -f k/killed.h5.partial ]] && break
  sleep 0.1
done
sleep 1 # well into the time loop
kill -9 "$pid"
wait "$pid" 2>/dev/null
fail=0
[[ -f k/killed.h5.partial ]] || { echo "FAIL: no partial file was being written"; fail=1; }
[[ -e k/killed.h5 ]] && { echo "FAIL: a killed run left k/killed.h5"; fail=1; }
[[ -e k/killed.xdmf ]] && { echo "FAIL: a killed run left k/killed.xdmf"; fail=1; }
PY=/usr/bin/python3
if [[ -f k/killed.h5.partial ]] && $PY -c "import h5py" 2>/dev/null; then
  # A SIGKILLed HDF5 file may not even open; if it does, it must say incomplete.
  $PY - <<'PY' || fail=1
import h5py, sys
try:
    f = h5py.File("k/killed.h5.partial", "r")
except OSError:
    sys.exit(0)
c = int(f.attrs.get("complete", -1))
if c != 0:
    print("FAIL: partial file has complete =", c)
    sys.exit(1)
PY
  if ! $PY "$here/../scripts/check_output.py" k/killed.h5.partial >/dev/null 2>&1; then :; else
    echo "FAIL: check_output.py accepts the killed file"
    fail=1
  fi
fi
[[ $fail -eq 0 ]] && echo "kill_run: killed run left only an incomplete .partial file"
exit $fail
