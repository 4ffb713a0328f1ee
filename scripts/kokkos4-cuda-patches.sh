# shellcheck shell=bash
# Patches of our own that let Kokkos 4.6 build with CUDA 13 (nvcc 13.0 here; Kokkos
# 4.6 predates it). Sourced by bootstrap-kokkos-source.sh when DLM_KOKKOS_CUDA=ON,
# after extraction into $WORK/src (never the given archive or folder). Each step
# stops if the text it expects changed, and leaves CUDA 12 builds as they were.

# 1. nvcc_wrapper falls back to -arch=sm_70 when no -arch is given (CMake's
#    compiler probe); CUDA 13 dropped everything below sm_75.
grep -q '^default_arch="sm_70"' "$WORK/src/kokkos/bin/nvcc_wrapper" ||
  die "nvcc_wrapper's default_arch changed"
sed -i 's/^default_arch="sm_70"/default_arch="sm_75"/' "$WORK/src/kokkos/bin/nvcc_wrapper"

# 2. Kokkos_Cuda_Instance.hpp: CUDA 13 changed cudaMemAdvise and
#    cudaMemPrefetchAsync to take a cudaMemLocation (and flags) instead of a
#    device id; the wrappers keep their device-id interface.
python3 - "$WORK/src/kokkos/core/src/Cuda/Kokkos_Cuda_Instance.hpp" <<'PY'
import sys
p = sys.argv[1]; t = open(p).read()
old_advise = "    return cudaMemAdvise(devPtr, count, advice, device);\n"
new_advise = ("#if CUDART_VERSION >= 13000\n"
              "    cudaMemLocation loc{};\n"
              "    loc.type = cudaMemLocationTypeDevice;\n"
              "    loc.id   = device;\n"
              "    return cudaMemAdvise(devPtr, count, advice, loc);\n"
              "#else\n" + old_advise + "#endif\n")
old_prefetch = ("    return cudaMemPrefetchAsync(devPtr, count, dstDevice,\n"
                "                                get_input_stream(stream));\n")
new_prefetch = ("#if CUDART_VERSION >= 13000\n"
                "    cudaMemLocation loc{};\n"
                "    loc.type = cudaMemLocationTypeDevice;\n"
                "    loc.id   = dstDevice;\n"
                "    return cudaMemPrefetchAsync(devPtr, count, loc, 0,\n"
                "                                get_input_stream(stream));\n"
                "#else\n" + old_prefetch + "#endif\n")
if t.count(old_advise) != 1 or t.count(old_prefetch) != 1:
    sys.exit("bootstrap-kokkos: Kokkos_Cuda_Instance.hpp layout changed")
open(p, "w").write(t.replace(old_advise, new_advise).replace(old_prefetch, new_prefetch))
PY

# 3. Kokkos_Cuda_Instance.hpp: CUDA 13 gave cudaGraphAddDependencies an edge-data
#    argument (nullptr: plain dependencies, as before).
python3 - "$WORK/src/kokkos/core/src/Cuda/Kokkos_Cuda_Instance.hpp" <<'PY'
import sys
p = sys.argv[1]; t = open(p).read()
old = "    return cudaGraphAddDependencies(graph, from, to, numDependencies);\n"
new = ("#if CUDART_VERSION >= 13000\n"
       "    return cudaGraphAddDependencies(graph, from, to, nullptr, numDependencies);\n"
       "#else\n" + old + "#endif\n")
if t.count(old) != 1:
    sys.exit("bootstrap-kokkos: Kokkos_Cuda_Instance.hpp layout changed (graph)")
open(p, "w").write(t.replace(old, new))
PY
