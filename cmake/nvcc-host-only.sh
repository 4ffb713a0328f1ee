#!/bin/bash
# CUDA builds: compiler launcher for nvcc_wrapper (CXX_COMPILER_LAUNCHER).
# A command marked --host-only (sources without Kokkos) runs the host compiler
# directly, minus nvcc's own flags; nvcc_wrapper's own --host-only would do
# the same but mangles quoted string defines (-DDLM_VERSION="..."). Every
# other command runs unchanged.
for a in "$@"; do
  [[ $a == --host-only ]] && host_only=1
done
[[ -z $host_only ]] && exec "$@"
shift # the compiler (nvcc_wrapper)
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
  --host-only | -expt-extended-lambda | --expt-extended-lambda | -extended-lambda | \
    --extended-lambda | -expt-relaxed-constexpr | --expt-relaxed-constexpr | \
    -Wext-lambda-captures-this | -arch=* | --arch=* | -arch | -ccbin=* | -G | -lineinfo) ;;
  -Xcompiler | -Xcudafe | -ccbin)
    [[ $1 == -Xcompiler ]] && { IFS=, read -ra x <<<"$2"; args+=("${x[@]}"); }
    shift
    ;;
  *) args+=("$1") ;;
  esac
  shift
done
exec "${NVCC_WRAPPER_DEFAULT_COMPILER:-g++}" "${args[@]}"
