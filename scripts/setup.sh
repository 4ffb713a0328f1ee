#!/usr/bin/env bash
# Installs what dlm needs on a Debian 12 machine, then configures and builds it.
#
#   scripts/setup.sh            # Debian packages, Kokkos prefix, build/ (Release)
#
# Environment:
#   DLM_KOKKOS_PREFIX  Kokkos + Kokkos Kernels prefix (default: .deps/kokkos);
#                      built by scripts/bootstrap-kokkos.sh when missing
#   Kokkos_ROOT        use your own Kokkos instead (e.g. a CUDA build); the
#                      bootstrap is skipped
#   DLM_BUILD_DIR      build folder (default: build)
#   DLM_CMAKE_ARGS     extra arguments for the CMake configure step
#   JOBS               parallel jobs (default: nproc)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
JOBS=${JOBS:-$(nproc)}
BUILD=${DLM_BUILD_DIR:-build}

packages=(build-essential cmake dpkg-dev libeigen3-dev libhdf5-dev catch2 libtomlplusplus-dev
  libcli11-dev libfmt-dev libsegyio-dev openmpi-bin libopenmpi-dev libhdf5-openmpi-dev python3 python3-numpy
  python3-h5py python3-matplotlib python3-segyio)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

cmake_args=(-DCMAKE_BUILD_TYPE=Release)
if [[ -n ${Kokkos_ROOT:-} ]]; then
  cmake_args+=(-DKokkos_ROOT="$Kokkos_ROOT")
else
  prefix=${DLM_KOKKOS_PREFIX:-$root/.deps/kokkos}
  JOBS=$JOBS scripts/bootstrap-kokkos.sh "$prefix"
  cmake_args+=(-DDLM_KOKKOS_PREFIX="$prefix")
fi
# shellcheck disable=SC2206
cmake_args+=(${DLM_CMAKE_ARGS:-})
mkdir -p "$BUILD"
cmake -S . -B "$BUILD" "${cmake_args[@]}" >"$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log"; exit 1; }
cmake --build "$BUILD" -j "$JOBS"
