#!/usr/bin/env bash
# Builds dlm for an NVIDIA GPU on this machine (nvcc, no GPU needed) and packs
# what a GPU machine needs to run perf/gpu/run.sh into one folder and tarball.
#
#   perf/gpu/build.sh [ARCH]        ARCH: Kokkos_ARCH_* name, default HOPPER90
#
# Steps: a CUDA + Serial Kokkos 4.6 (static) in .deps/kokkos-4.6-cuda-<arch> with
# scripts/bootstrap-kokkos.sh (a no-op once built); dlm, dlm_tests and
# dlm_bench in build-cuda-<arch> (-DKokkos_ENABLE_CUDA=ON -DDLM_BUILD_PERF=ON);
# dlm_copy_bw (perf/gpu/copy_bw.cpp); then the pack, build-cuda-<arch>/pack:
#   bin/      the four programs, stripped
#   lib/      the Debian shared libraries they load (from ldd), less glibc and
#             libcuda, which the GPU machine has; run with LD_LIBRARY_PATH=lib
#   src/      the repository files the tests read (inputs/, scripts/check_output.py)
#   MANIFEST  versions, options, the source path the tests were built with
# and build-cuda-<arch>/dlm-gpu-pack.tar.gz of the same.
#
# Environment: DLM_KOKKOS_SOURCE, DLM_KOKKOS_KERNELS_SOURCE (default: the
# Kokkos 4.6 release archives in ../shared/deps), JOBS (default nproc).
# Nothing in CI depends on this script.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
arch=${1:-HOPPER90}
lower=$(echo "$arch" | tr '[:upper:]' '[:lower:]')
short=${lower//[a-z]/}
JOBS=${JOBS:-$(nproc)}
prefix=$root/.deps/kokkos-4.6-cuda-$lower
build=$root/build-cuda-${lower:0:1}$short
pack=$build/pack
deps=$root/../shared/deps
export DLM_KOKKOS_SOURCE=${DLM_KOKKOS_SOURCE:-$deps/kokkos-4.6.01.tar.gz}
export DLM_KOKKOS_KERNELS_SOURCE=${DLM_KOKKOS_KERNELS_SOURCE:-$deps/kokkos-kernels-4.6.02.tar.gz}
t0=$SECONDS
stamp() { echo "perf/gpu/build.sh: $* ($((SECONDS - t0)) s)"; }

# OpenMP off: the GPU runs the kernels, and every host backend doubles the
# engine units nvcc compiles.
DLM_KOKKOS_CUDA=ON DLM_KOKKOS_ARCH=$arch DLM_KOKKOS_OPENMP=OFF JOBS=$JOBS \
  scripts/bootstrap-kokkos.sh "$prefix"
stamp "Kokkos in $prefix"

mkdir -p "$build"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DKokkos_ENABLE_CUDA=ON "-DKokkos_ARCH_$arch=ON" \
  -DDLM_KOKKOS_PREFIX="$prefix" -DDLM_BUILD_PERF=ON -DDLM_ENABLE_MPI=OFF \
  >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 1; }
grep -E '^-- dlm: ' "$build/configure.log"
if ! cmake --build "$build" -j "$JOBS" --target dlm dlm_tests dlm_bench >"$build/build.log" 2>&1; then
  grep -E -B2 -A6 'error' "$build/build.log" | head -n 60 >&2
  echo "perf/gpu/build.sh: build failed ($build/build.log)" >&2
  exit 1
fi
grep -E 'Linking|Built target (dlm|dlm_tests|dlm_bench)$' "$build/build.log" || true
echo "warnings in the build log: $(grep -c 'warning' "$build/build.log" || true)"
stamp "dlm built in $build"

cmake -S perf/gpu -B "$build/copy_bw" -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$prefix" \
  -DCMAKE_CXX_COMPILER="$prefix/bin/nvcc_wrapper" >"$build/copy_bw-configure.log" 2>&1 ||
  { cat "$build/copy_bw-configure.log"; exit 1; }
cmake --build "$build/copy_bw" -j "$JOBS" >"$build/copy_bw-build.log" 2>&1 ||
  { cat "$build/copy_bw-build.log"; exit 1; }
stamp "dlm_copy_bw built"

# --- the pack ---------------------------------------------------------------
rm -rf "$pack"
mkdir -p "$pack/bin" "$pack/lib" "$pack/src/scripts" "$pack/src/tests"
for p in dlm tests/dlm_tests dlm_bench; do # dlm_tests: built in tests/
  cp "$build/$p" "$pack/bin/"
done
cp "$build/copy_bw/dlm_copy_bw" "$pack/bin/"
# Symbols are not needed to run; the CUDA fat binaries stay.
strip --strip-unneeded "$pack"/bin/*
cp -r inputs "$pack/src/"
cp scripts/check_output.py "$pack/src/scripts/"
cp tests/*.sh tests/*.py "$pack/src/tests/"

# glibc's own libraries and the driver's libcuda come with the GPU machine.
system_lib='^(linux-vdso|ld-linux-x86-64|libc|libm|libpthread|libdl|librt|libresolv|libutil|libanl|libnss_.*|libcuda|libnvidia-.*)\.so'
for p in "$pack"/bin/*; do
  ldd "$p" | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}'
done | sort -u | while read -r name path; do
  [[ $name =~ $system_lib ]] && continue
  cp -L "$path" "$pack/lib/$name"
done
strip --strip-unneeded "$pack"/lib/* 2>/dev/null || true

# Check that the pack resolves on its own: every library either in lib/ or
# one of the system ones above.
missing=0
for p in "$pack"/bin/* "$pack"/lib/*; do
  while read -r name path; do
    if [[ $path == "not" ]]; then
      [[ $name =~ $system_lib ]] || { echo "unresolved: $name (needed by $p)" >&2; missing=1; }
    elif [[ ! $name =~ $system_lib && $path != "$pack/lib/"* ]]; then
      echo "not from the pack: $name -> $path (needed by $p)" >&2
      missing=1
    fi
  done < <(LD_LIBRARY_PATH=$pack/lib ldd "$p" 2>/dev/null | awk '$2 == "=>" {print $1, $3}')
done
[[ $missing -eq 0 ]] || { echo "perf/gpu/build.sh: the pack does not resolve on its own" >&2; exit 1; }

{
  echo "arch=$arch"
  echo "source_dir=$root"
  echo "build_dir=$build"
  echo "git=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- . || echo '+dirty')"
  echo "kokkos_stamp=$(cat "$prefix/.dlm-kokkos-stamp")"
  echo "nvcc=$(nvcc --version | tail -n1)"
  echo "cxx=$(g++ -dumpfullversion)"
  echo "built=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
} >"$pack/MANIFEST"
tar -czf "$build/dlm-gpu-pack.tar.gz" -C "$build" pack
du -sh "$pack" "$pack/bin" "$pack/lib" "$build/dlm-gpu-pack.tar.gz"
stamp "packed $pack"
