# shellcheck shell=bash
# The source route of bootstrap-kokkos.sh: Kokkos and Kokkos Kernels from the
# release archives or folders in DLM_KOKKOS_SOURCE / DLM_KOKKOS_KERNELS_SOURCE
# (e.g. Kokkos 4.6.01 and Kokkos Kernels 4.6.02). Sourced by bootstrap-kokkos.sh,
# which has set PREFIX, SCRIPT_DIR, JOBS, CUDA, ARCH, OPENMP, STAMP and stamp_is.
# The given sources are never modified: they are extracted or copied into WORK
# and patched there.

WORK=${DLM_BOOTSTRAP_WORK:-$(dirname "$PREFIX")/kokkos-work/$(basename "$PREFIX")}

die() {
  echo "bootstrap-kokkos: $*" >&2
  exit 1
}
for var in DLM_KOKKOS_SOURCE DLM_KOKKOS_KERNELS_SOURCE; do
  [[ -n ${!var:-} ]] || die "the source route needs both DLM_KOKKOS_SOURCE and DLM_KOKKOS_KERNELS_SOURCE ($var is unset)"
  [[ -e ${!var} ]] || die "$var=${!var} does not exist"
done
K_SRC=$(realpath "$DLM_KOKKOS_SOURCE")
KK_SRC=$(realpath "$DLM_KOKKOS_KERNELS_SOURCE")

# An archive is checked against SHA256SUMS beside it, when present: a listed
# archive must match, and an unlisted one is refused (a sums file that does
# not know it means the wrong file). The hash goes into the stamp either way.
source_id() {
  local src=$1 sums sum listed
  if [[ -d $src ]]; then
    echo "dir:$src"
    return
  fi
  sum=$(sha256sum "$src" | cut -d' ' -f1)
  sums=$(dirname "$src")/SHA256SUMS
  if [[ -f $sums ]]; then
    listed=$(awk -v f="$(basename "$src")" '{n = $2; sub(/^\*/, "", n)} n == f {print $1}' "$sums")
    [[ -n $listed ]] || die "$(basename "$src") is not listed in $sums"
    [[ $listed == "$sum" ]] || die "SHA256 mismatch for $src (expected $listed, got $sum)"
  else
    echo "bootstrap-kokkos: no SHA256SUMS beside $src; its sha256 is $sum" >&2
  fi
  echo "sha256:$sum"
}
# The top-level CMakeLists.txt of a source folder or archive.
top_cmakelists() {
  local src=$1 top
  if [[ -d $src ]]; then
    cat "$src/CMakeLists.txt"
  else
    top=$(tar -tf "$src" | awk 'NR == 1')
    top=${top%%/*}
    tar -xOf "$src" "$top/CMakeLists.txt"
  fi
}
# VERSION_MAJOR.MINOR.PATCH as set in a CMakeLists.txt (set or SET).
cmake_version() {
  awk -v p="$1" 'tolower($1) ~ /^set\(/ {
      for (k = 1; k <= 3; k++) { key = (k == 1 ? "MAJOR" : (k == 2 ? "MINOR" : "PATCH"))
        if ($1 ~ ("\\(" p "_VERSION_" key "$")) { v = $2; sub(/\).*/, "", v); x[k] = v } } }
    END { if (x[1] != "" && x[2] != "" && x[3] != "") print x[1] "." x[2] "." x[3] }'
}

K_ID=$(source_id "$K_SRC")
KK_ID=$(source_id "$KK_SRC")
K_VERSION=$(top_cmakelists "$K_SRC" | cmake_version Kokkos)
KK_VERSION=$(top_cmakelists "$KK_SRC" | cmake_version KokkosKernels)
[[ -n $K_VERSION ]] || die "no Kokkos version found in $K_SRC (is it a Kokkos source?)"
[[ -n $KK_VERSION ]] || die "no Kokkos Kernels version found in $KK_SRC (is it a Kokkos Kernels source?)"
[[ ${K_VERSION%%.*} -ge 4 ]] || die "the source route is for Kokkos 4 (found $K_VERSION); the default route builds 3.4.01"
[[ $K_VERSION == "${KK_VERSION%.*}".* ]] ||
  echo "bootstrap-kokkos: warning: Kokkos $K_VERSION with Kokkos Kernels $KK_VERSION (minor versions differ)" >&2

# Kokkos Kernels without any explicit instantiation: dlm calls only
# KokkosBlas::dot (engine) and, in the tests, dot and spmv, which then compile
# in dlm's own units. KK then builds two small files instead of its ETI list.
# SPARSE is needed for KokkosSparse's headers (and pulls in the other
# components' headers); vendor TPLs stay off, so a CUDA build needs no cuBLAS
# or cuSPARSE at run time.
options="source=kokkos;kokkos=${K_VERSION};kernels=${KK_VERSION};kokkos_src=${K_ID};kernels_src=${KK_ID}"
options+=";serial=ON;openmp=${OPENMP};cuda=${CUDA}"
[[ $CUDA == ON ]] && options+=";arch=${ARCH};cudapatches=k4-2"
options+=";eti=none;components=blas,sparse;tpls=none;cxx=$(${CXX:-c++} -dumpfullversion 2>/dev/null || echo unknown)"

if stamp_is "$options"; then
  echo "bootstrap-kokkos: up to date in $PREFIX ($options)"
  return 0
fi
echo "bootstrap-kokkos: building into $PREFIX ($options)"
t0=$SECONDS

# Runs a step with its output in a log; on failure shows the log's tail.
logged() {
  local log=$1
  shift
  if ! "$@" >"$log" 2>&1; then
    tail -n 40 "$log" >&2
    die "failed: $* (full log: $log)"
  fi
}

rm -rf "$WORK/src"
mkdir -p "$WORK/src/kokkos" "$WORK/src/kokkos-kernels"
unpack() {
  if [[ -d $1 ]]; then
    cp -a "$1/." "$2/"
  else
    tar -xf "$1" -C "$2" --strip-components=1
  fi
}
unpack "$K_SRC" "$WORK/src/kokkos"
unpack "$KK_SRC" "$WORK/src/kokkos-kernels"

if [[ $CUDA == ON ]]; then
  # shellcheck source=scripts/kokkos4-cuda-patches.sh
  source "$SCRIPT_DIR/kokkos4-cuda-patches.sh"
fi

COMMON_ARGS=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX"
  -DCMAKE_CXX_STANDARD=17 -DCMAKE_CXX_EXTENSIONS=OFF -DBUILD_SHARED_LIBS=OFF
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON)
KOKKOS_ARGS=("${COMMON_ARGS[@]}" -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP="$OPENMP"
  -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF -DKokkos_ENABLE_BENCHMARKS=OFF)
if [[ $CUDA == ON ]]; then
  KOKKOS_ARGS+=(-DKokkos_ENABLE_CUDA=ON "-DKokkos_ARCH_${ARCH}=ON"
    -DCMAKE_CXX_COMPILER="$WORK/src/kokkos/bin/nvcc_wrapper")
fi
rm -rf "$WORK/build-kokkos" "$WORK/build-kernels"
logged "$WORK/kokkos-configure.log" cmake -S "$WORK/src/kokkos" -B "$WORK/build-kokkos" "${KOKKOS_ARGS[@]}"
logged "$WORK/kokkos-build.log" cmake --build "$WORK/build-kokkos" -j "$JOBS"
logged "$WORK/kokkos-install.log" cmake --install "$WORK/build-kokkos"
t1=$SECONDS

KK_ARGS=("${COMMON_ARGS[@]}" -DKokkos_ROOT="$PREFIX" -DCMAKE_PREFIX_PATH="$PREFIX"
  -DKokkosKernels_ENABLE_ALL_COMPONENTS=OFF -DKokkosKernels_ENABLE_COMPONENT_BLAS=ON
  -DKokkosKernels_ENABLE_COMPONENT_SPARSE=ON
  -DKokkosKernels_ADD_DEFAULT_ETI=OFF
  -DKokkosKernels_INST_DOUBLE=OFF -DKokkosKernels_INST_FLOAT=OFF
  -DKokkosKernels_INST_ORDINAL_INT=OFF -DKokkosKernels_INST_OFFSET_INT=OFF
  -DKokkosKernels_INST_OFFSET_SIZE_T=OFF -DKokkosKernels_INST_LAYOUTLEFT=OFF
  -DKokkosKernels_ENABLE_TESTS=OFF -DKokkosKernels_ENABLE_EXAMPLES=OFF
  -DKokkosKernels_ENABLE_PERFTESTS=OFF -DKokkosKernels_ENABLE_BENCHMARK=OFF
  -DKokkosKernels_ENABLE_TPL_BLAS=OFF -DKokkosKernels_ENABLE_TPL_LAPACK=OFF
  -DKokkosKernels_ENABLE_TPL_CUBLAS=OFF -DKokkosKernels_ENABLE_TPL_CUSPARSE=OFF
  -DKokkosKernels_ENABLE_TPL_CUSOLVER=OFF)
if [[ $CUDA == ON ]]; then
  KK_ARGS+=(-DCMAKE_CXX_COMPILER="$PREFIX/bin/nvcc_wrapper")
fi
logged "$WORK/kernels-configure.log" cmake -S "$WORK/src/kokkos-kernels" -B "$WORK/build-kernels" "${KK_ARGS[@]}"
logged "$WORK/kernels-build.log" cmake --build "$WORK/build-kernels" -j "$JOBS"
logged "$WORK/kernels-install.log" cmake --install "$WORK/build-kernels"

echo "$options" >"$STAMP"
echo "bootstrap-kokkos: installed Kokkos ${K_VERSION} + Kokkos Kernels ${KK_VERSION} in $PREFIX" \
  "(Kokkos $((t1 - t0)) s, Kokkos Kernels $((SECONDS - t1)) s; logs in $WORK)"
