#!/usr/bin/env bash
# SIGTERM (SIGINT) stops a run with status 143 (130) after writing
# PREFIX.checkpoint.h5, leaving the output .partial; `--restart` finishes it.
#   tests/signal_restart.sh DLM_BINARY SCENE
set -u
dlm=$1
scene=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail=0
for sig in TERM INT; do
  want=$([[ $sig == TERM ]] && echo 143 || echo 130)
  OMP_NUM_THREADS=1 "$dlm" run "$scene" --set output.folder=\"s\" --set output.prefix=\"sig\" \
    --set time.duration=2000.0 >run.log 2>&1 &
  pid=$!
  for _ in $(seq 1 600); do
    [[ -f s/sig.h5.partial ]] && break
    sleep 0.1
  done
  sleep 1 # well into the time loop
  kill -"$sig" "$pid"
  wait "$pid"
  rc=$?
  [[ $rc -eq $want ]] || { echo "FAIL: SIG$sig gave status $rc, want $want"; cat run.log; fail=1; }
  grep -q "interrupted at step [0-9]*: checkpoint written to s/sig.checkpoint.h5" run.log ||
    { echo "FAIL: SIG$sig: no 'interrupted at step' line"; cat run.log; fail=1; }
  [[ -f s/sig.checkpoint.h5 ]] || { echo "FAIL: SIG$sig left no checkpoint"; fail=1; }
  [[ -f s/sig.h5.partial && ! -e s/sig.h5 ]] || { echo "FAIL: SIG$sig: output not .partial"; fail=1; }
done
# Restart with a short duration is another scene: refused, status 2.
OMP_NUM_THREADS=1 "$dlm" run "$scene" --set output.folder=\"s\" --set output.prefix=\"sig\" \
  --restart s/sig.checkpoint.h5 >refused.log 2>&1
rc=$?
[[ $rc -eq 2 ]] && grep -q "different scene" refused.log ||
  { echo "FAIL: restart with another scene gave status $rc"; cat refused.log; fail=1; }
[[ $fail -eq 0 ]] && echo "signal_restart: SIGTERM/SIGINT wrote a checkpoint and exited 143/130"
exit $fail
