#!/usr/bin/env bash
# Gathered against collective HDF5 writes of a volume snapshot on 1-4 ranks
# (perf/snapshot_io.cpp; perf/RESULTS.md, "Scale out: one output file").
# Writes perf/snapshot_io.csv and perf/snapshot_io.log.
#   perf/run_snapshot_io.sh [SIZES] [REPEATS]    (default "96 160 256", 3)
# Needs Debian's parallel HDF5 (libhdf5-openmpi-dev). Where it is not
# installed, its two packages are fetched with `apt-get download` and
# unpacked under .deps/hdf5-openmpi (no root, nothing installed): dlm itself
# never links it.
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${1:-96 160 256}
repeats=${2:-3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

inc=/usr/include/hdf5/openmpi
lib=/usr/lib/x86_64-linux-gnu
if [ ! -f "$inc/hdf5.h" ]; then
  root=$(pwd)/.deps/hdf5-openmpi
  if [ ! -f "$root/usr/include/hdf5/openmpi/hdf5.h" ]; then
    mkdir -p "$root/debs"
    (cd "$root/debs" && apt-get download libhdf5-openmpi-dev libhdf5-openmpi-103-1)
    for d in "$root"/debs/*.deb; do dpkg -x "$d" "$root"; done
  fi
  inc=$root/usr/include/hdf5/openmpi
  lib=$root/usr/lib/x86_64-linux-gnu
fi
bin=$(mktemp -d)
trap 'rm -rf "$bin"' EXIT
mpicxx -O2 -std=c++17 -Wall -Wextra -I"$inc" perf/snapshot_io.cpp -o "$bin/snapshot_io" \
  -L"$lib" -lhdf5_openmpi -Wl,-rpath,"$lib"

csv=perf/snapshot_io.csv
log=perf/snapshot_io.log
folder=${SNAPSHOT_IO_FOLDER:-$bin}
{
  echo "# perf/run_snapshot_io.sh '$sizes' $repeats, $(date -u +%F), $(git rev-parse --short HEAD)"
  echo "# $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores;" \
    "files in $folder ($(df -T "$folder" | awk 'NR==2 {print $2}'))"
  echo "# $(mpirun --version | head -n1); HDF5 $(grep -m1 'H5_VERSION ' "$inc/H5pubconf.h" | awk '{print $3}')"
} | tee "$log"
echo "method,n,ranks,grid,repeat,mb,seconds,mb_per_s,check" | tee "$csv"
for n in $sizes; do
  for ranks in 1 2 3 4; do
    mpirun --oversubscribe -np "$ranks" "$bin/snapshot_io" "$n" "$repeats" "$folder" | tee -a "$csv"
  done
done
cat "$csv" >>"$log"
