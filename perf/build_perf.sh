#!/usr/bin/env bash
# Builds perf programs into an existing build folder (scripts/setup.sh makes
# build/), switching on -DDLM_BUILD_PERF=ON, which a plain build leaves off.
#   perf/build_perf.sh BUILD TARGET...      e.g. perf/build_perf.sh build dlm_bench
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
shift
if [[ ! -f $build/CMakeCache.txt ]]; then
  echo "perf/build_perf.sh: $build is not a configured build folder; run scripts/setup.sh first" >&2
  exit 2
fi
cmake -S . -B "$build" -DDLM_BUILD_PERF=ON >"$build/configure-perf.log" 2>&1 ||
  { cat "$build/configure-perf.log"; exit 1; }
for target in "$@"; do
  cmake --build "$build" --target "$target" -j "${JOBS:-$(nproc)}"
done
