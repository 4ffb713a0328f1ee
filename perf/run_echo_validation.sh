#!/bin/bash
# The planner's echo term against measured echoes (perf/echo_validation.py):
# isotropic, VTI tilted 30 and Igel (paper order) media, spacings 5 and 4 m,
# the default layers, a thin sponge and a free surface; each scene against the
# same scene in a box too large to echo (perf/RESULTS.md, "The planner's echo
# term"). Usage, from the repository root: perf/run_echo_validation.sh [BUILD_DIR]
set -euo pipefail
B=${1:-build}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=false KOKKOS_DISABLE_WARNINGS=1
/usr/bin/python3 perf/echo_validation.py "$B"/dlm --media iso,vti30,igel-paper --spacings 5,4 \
  --layers default,thin,surface --duration 0.35 --csv perf/echo_validation.csv | tee perf/echo_validation.log
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores;" \
  "commit $(git rev-parse --short HEAD); date $(date -u +%F)" | tee -a perf/echo_validation.log
