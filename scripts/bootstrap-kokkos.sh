#!/usr/bin/env bash
# Builds Kokkos and Kokkos Kernels and installs them into PREFIX.
#
#   scripts/bootstrap-kokkos.sh PREFIX
#
# Two routes:
#   default  Kokkos + Kokkos Kernels 3.4.01 (OpenMP + Serial) from Debian's own
#            trilinos source package. Why: Debian's binary libtrilinos-kokkos-dev
#            is Serial-only; the trilinos 13.2.0 source package carries 3.4.01.
#   source   DLM_KOKKOS_SOURCE and DLM_KOKKOS_KERNELS_SOURCE name a Kokkos and a
#            Kokkos Kernels release (a .tar.gz archive or an extracted folder),
#            e.g. Kokkos 4.6.01 for CUDA 12/13 and Hopper. An archive is checked
#            against a SHA256SUMS file next to it when there is one.
#
# Environment knobs (all optional):
#   DLM_KOKKOS_SOURCE=PATH          Kokkos archive or folder (source route)
#   DLM_KOKKOS_KERNELS_SOURCE=PATH  Kokkos Kernels archive or folder (source route)
#   DLM_KOKKOS_CUDA=ON        also enable the CUDA backend (needs nvcc)
#   DLM_KOKKOS_ARCH=AMPERE86  Kokkos_ARCH_* for CUDA (AMPERE86: RTX 3090 class;
#                             AMPERE80: A100; HOPPER90: H100/H200, Kokkos 4 only)
#   DLM_KOKKOS_OPENMP=ON      the OpenMP backend (OFF: Serial as the only host
#                             backend, e.g. for a CUDA build that compiles faster)
#   DLM_BOOTSTRAP_WORK=DIR    where sources are fetched and built (default:
#                             PREFIX/../kokkos-work; source route:
#                             PREFIX/../kokkos-work/$(basename PREFIX))
#   JOBS=N                    parallel build jobs (default: nproc)
#
# Idempotent: a stamp in PREFIX records versions and options; a second run
# with the same options only checks the stamp.
set -euo pipefail

if [[ $# -ne 1 ]]; then
  echo "usage: $0 PREFIX" >&2
  exit 2
fi
SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$1"
PREFIX=$(cd "$1" && pwd)
WORK=${DLM_BOOTSTRAP_WORK:-$(dirname "$PREFIX")/kokkos-work}
JOBS=${JOBS:-$(nproc)}
CUDA=${DLM_KOKKOS_CUDA:-OFF}
ARCH=${DLM_KOKKOS_ARCH:-AMPERE86}
OPENMP=${DLM_KOKKOS_OPENMP:-ON}
STAMP="$PREFIX/.dlm-kokkos-stamp"
stamp_is() {
  [[ -f $STAMP && "$(cat "$STAMP")" == "$1" &&
    -f $PREFIX/lib/cmake/Kokkos/KokkosConfig.cmake &&
    -f $PREFIX/lib/cmake/KokkosKernels/KokkosKernelsConfig.cmake ]]
}

if [[ -n ${DLM_KOKKOS_SOURCE:-} || -n ${DLM_KOKKOS_KERNELS_SOURCE:-} ]]; then
  # shellcheck source=scripts/bootstrap-kokkos-source.sh
  source "$SCRIPT_DIR/bootstrap-kokkos-source.sh"
  exit 0
fi
TRILINOS_VERSION=13.2.0
KOKKOS_VERSION=3.4.01
TOPDIR=Trilinos-trilinos-release-13-2-0

options="kokkos=${KOKKOS_VERSION};kernels=${KOKKOS_VERSION};trilinos=${TRILINOS_VERSION};serial=ON;openmp=${OPENMP};cuda=${CUDA}"
[[ $CUDA == ON ]] && options+=";arch=${ARCH};cudapatches=1"
options+=";eti=float,double,int,int;blas=dot,nrm2,axpby,update,scal;sparse=spmv;cxx=$(${CXX:-c++} -dumpfullversion 2>/dev/null || echo unknown)"

if stamp_is "$options"; then
  echo "bootstrap-kokkos: up to date in $PREFIX ($options)"
  exit 0
fi

echo "bootstrap-kokkos: building into $PREFIX ($options)"
mkdir -p "$WORK"
cd "$WORK"

# --- 1. Source package through a private apt configuration ----------------
# The system's own sources with deb-src; /etc/apt is left untouched.
src_tarball() { ls "$WORK"/trilinos_${TRILINOS_VERSION}*.orig.tar.* 2>/dev/null | head -n1; }
if [[ -z $(src_tarball) ]]; then
  APTDIR="$WORK/apt"
  mkdir -p "$APTDIR/sources.list.d" "$APTDIR/lists/partial"
  found=0
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -f $f ]] || continue
    sed -E 's/^Types:.*/Types: deb-src/' "$f" >"$APTDIR/sources.list.d/$(basename "$f")"
    found=1
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [[ -f $f ]] || continue
    grep -E '^deb ' "$f" | sed -E 's/^deb /deb-src /' >"$APTDIR/sources.list.d/$(basename "$f").list" || true
    found=1
  done
  if [[ $found -eq 0 ]]; then
    echo "bootstrap-kokkos: no apt sources found under /etc/apt to derive deb-src from" >&2
    exit 1
  fi
  APT_OPTS=(-o Dir::Etc::sourcelist=/dev/null -o Dir::Etc::sourceparts="$APTDIR/sources.list.d"
    -o Dir::State::Lists="$APTDIR/lists" -o APT::Get::List-Cleanup=0)
  apt-get "${APT_OPTS[@]}" update -qq
  # apt verifies the .dsc and tarball hashes against the signed index.
  (cd "$WORK" && apt-get "${APT_OPTS[@]}" source --download-only trilinos)
fi
TARBALL=$(src_tarball)
if [[ -z $TARBALL ]]; then
  echo "bootstrap-kokkos: trilinos ${TRILINOS_VERSION} source tarball not found in $WORK" >&2
  exit 1
fi

# --- 2. Extract only Kokkos and Kokkos Kernels ------------------------------
rm -rf "$WORK/src"
mkdir -p "$WORK/src"
tar -xf "$TARBALL" -C "$WORK/src" --strip-components=2 --wildcards \
  "${TOPDIR}/packages/kokkos/*" "${TOPDIR}/packages/kokkos-kernels/*"
grep -q "set(Kokkos_VERSION_PATCH ${KOKKOS_VERSION##*.})" "$WORK/src/kokkos/CMakeLists.txt" ||
  { echo "bootstrap-kokkos: unexpected Kokkos version in source" >&2; exit 1; }

# Debian's gcc-13 patch (harmless for gcc 12): Kokkos_MemoryPool.cpp uses uint32_t.
sed -i '0,/#include/s//#include <cstdint>\n#include/' "$WORK/src/kokkos/core/src/impl/Kokkos_MemoryPool.cpp"

# CUDA 12/13: our patches for Kokkos 3.4 (it predates CUDA 12).
if [[ $CUDA == ON ]]; then
  # shellcheck source=scripts/kokkos-cuda-patches.sh
  source "$SCRIPT_DIR/kokkos-cuda-patches.sh"
fi

# Kokkos Kernels: instantiate only what dlm calls (BLAS-1 dot, nrm2, axpby,
# update, scal; single-vector spmv). The full ETI list takes ~30 min on 2 cores.
# Every other function keeps its (empty) ETI headers and stays header-only.
KK_ETI_CMAKE="$WORK/src/kokkos-kernels/src/kokkoskernels_eti.cmake"
python3 - "$KK_ETI_CMAKE" <<'PY'
import sys
path = sys.argv[1]
text = open(path).read()
anchor = "    OUTPUT_VARIABLE ETI_COMP_IS_ENABLED\n  )\n"
if anchor not in text:
    sys.exit("bootstrap-kokkos: ETI macro layout changed; cannot restrict the ETI list")
patch = anchor + (
    "  # dlm: restrict explicit instantiation to the functions dlm calls\n"
    "  SET(DLM_ETI_KEEP Blas1_dot Blas1_nrm2 Blas1_axpby Blas1_update Blas1_scal Sparse_spmv)\n"
    "  IF (NOT \"${FUNCTION_NAME}\" IN_LIST DLM_ETI_KEEP)\n"
    "    SET(ETI_COMP_IS_ENABLED FALSE)\n"
    "  ENDIF()\n")
open(path, "w").write(text.replace(anchor, patch, 1))
PY

# --- 3. Build and install ---------------------------------------------------
KOKKOS_ARGS=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX"
  -DCMAKE_CXX_STANDARD=17 -DCMAKE_CXX_EXTENSIONS=OFF -DBUILD_SHARED_LIBS=OFF
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON
  -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP="$OPENMP")
if [[ $CUDA == ON ]]; then
  KOKKOS_ARGS+=(-DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON "-DKokkos_ARCH_${ARCH}=ON"
    -DCMAKE_CXX_COMPILER="$WORK/src/kokkos/bin/nvcc_wrapper")
fi
rm -rf "$WORK/build-kokkos" "$WORK/build-kernels"
cmake -S "$WORK/src/kokkos" -B "$WORK/build-kokkos" "${KOKKOS_ARGS[@]}" >"$WORK/kokkos-configure.log"
cmake --build "$WORK/build-kokkos" -j "$JOBS" >"$WORK/kokkos-build.log"
cmake --install "$WORK/build-kokkos" >/dev/null

KK_ARGS=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX"
  -DCMAKE_CXX_STANDARD=17 -DCMAKE_CXX_EXTENSIONS=OFF -DBUILD_SHARED_LIBS=OFF
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON
  -DCMAKE_PREFIX_PATH="$PREFIX" -DKokkos_ROOT="$PREFIX"
  -DKokkosKernels_ENABLED_COMPONENTS="BLAS;SPARSE"
  -DKokkosKernels_ADD_DEFAULT_ETI=OFF
  -DKokkosKernels_INST_DOUBLE=ON -DKokkosKernels_INST_FLOAT=ON
  -DKokkosKernels_INST_ORDINAL_INT=ON -DKokkosKernels_INST_OFFSET_INT=ON
  -DKokkosKernels_INST_OFFSET_SIZE_T=OFF -DKokkosKernels_INST_LAYOUTLEFT=ON
  -DKokkosKernels_INST_MEMSPACE_HOSTSPACE=ON
  -DKokkosKernels_INST_EXECSPACE_OPENMP="$OPENMP" -DKokkosKernels_INST_EXECSPACE_SERIAL=ON
  -DKokkosKernels_ENABLE_TESTS=OFF -DKokkosKernels_ENABLE_EXAMPLES=OFF
  -DKokkosKernels_ENABLE_TPL_BLAS=OFF -DKokkosKernels_ENABLE_TPL_LAPACK=OFF)
if [[ $CUDA == ON ]]; then
  KK_ARGS+=(-DKokkosKernels_INST_EXECSPACE_CUDA=ON -DKokkosKernels_INST_MEMSPACE_CUDASPACE=ON
    -DKokkosKernels_INST_MEMSPACE_CUDAUVMSPACE=OFF
    -DCMAKE_CXX_COMPILER="$PREFIX/bin/nvcc_wrapper")
fi
cmake -S "$WORK/src/kokkos-kernels" -B "$WORK/build-kernels" "${KK_ARGS[@]}" >"$WORK/kernels-configure.log"
cmake --build "$WORK/build-kernels" -j "$JOBS" >"$WORK/kernels-build.log"
cmake --install "$WORK/build-kernels" >/dev/null

echo "$options" >"$STAMP"
echo "bootstrap-kokkos: installed Kokkos ${KOKKOS_VERSION} + Kokkos Kernels ${KOKKOS_VERSION} in $PREFIX"
