# Patches of our own that let Kokkos 3.4.01 and Kokkos Kernels 3.4.01 build with
# CUDA 12/13 (nvcc 13.0 here). Sourced by bootstrap-kokkos.sh when DLM_KOKKOS_CUDA=ON,
# after extraction; uses $WORK. Each step stops if the text it expects changed.

  # 1. nvcc_wrapper falls back to -arch=sm_35 when no -arch is given (CMake's
  #    compiler probe); CUDA 12 dropped sm_35, CUDA 13 everything below sm_75.
  sed -i 's/^default_arch="sm_35"/default_arch="sm_75"/' "$WORK/src/kokkos/bin/nvcc_wrapper"
  # 2. Kokkos_Cuda_Half.hpp (CUDA >= 11.1 branch): pass half_t to the
  #    __half2* intrinsics without the explicit cast to __half (rejected by
  #    nvcc 13) and calls __half2double, which cuda_fp16.h does not declare.
  python3 - "$WORK/src/kokkos/core/src/Cuda/Kokkos_Cuda_Half.hpp" <<'PY'
import re, sys
p = sys.argv[1]; t = open(p).read()
t, n1 = re.subn(r"^  return __half2double\(val\);$",
                "  return static_cast<double>(__half2float(half_t::impl_type(val)));", t, flags=re.M)
t, n2 = re.subn(r"^  return (__half2\w+)\(val\);$", r"  return \1(half_t::impl_type(val));", t, flags=re.M)
if n1 != 1 or n2 != 7:
    sys.exit("bootstrap-kokkos: Kokkos_Cuda_Half.hpp layout changed (%d, %d)" % (n1, n2))
open(p, "w").write(t)
PY
  # 3. Kokkos_CudaSpace.cpp: CUDA 13 changed cudaMemPrefetchAsync to
  #    (ptr, count, cudaMemLocation, flags, stream).
  python3 - "$WORK/src/kokkos/core/src/Cuda/Kokkos_CudaSpace.cpp" <<'PY'
import sys
p = sys.argv[1]; t = open(p).read()
old = ("    CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, space.cuda_device(),\n"
       "                                        space.cuda_stream()));\n")
new = ("#if CUDART_VERSION >= 13000\n"
       "    cudaMemLocation loc{};\n"
       "    loc.type = cudaMemLocationTypeDevice;\n"
       "    loc.id   = space.cuda_device();\n"
       "    CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, loc, 0, space.cuda_stream()));\n"
       "#else\n" + old + "#endif\n")
if t.count(old) != 1:
    sys.exit("bootstrap-kokkos: Kokkos_CudaSpace.cpp layout changed")
open(p, "w").write(t.replace(old, new))
PY
  # 4. Kokkos_Cuda_Half.hpp (CUDA >= 11.1 branch) declares but never defines
  #    cast_to_half(bool) / cast_from_half<bool> (nvcc warning #821-D; a link
  #    error if half_t<->bool is used). Define them as in the < 11.1 branch.
  python3 - "$WORK/src/kokkos/core/src/Cuda/Kokkos_Cuda_Half.hpp" <<'PY'
import sys
p = sys.argv[1]; t = open(p).read()
anchor = "#else  // CUDA 11.1 versions follow\n"
if t.count(anchor) != 1:
    sys.exit("bootstrap-kokkos: Kokkos_Cuda_Half.hpp layout changed (bool)")
add = ("\nKOKKOS_INLINE_FUNCTION\n"
       "half_t cast_to_half(bool val) { return cast_to_half(static_cast<float>(val)); }\n"
       "template <class T>\n"
       "KOKKOS_INLINE_FUNCTION std::enable_if_t<std::is_same<T, bool>::value, T>\n"
       "cast_from_half(half_t val) {\n"
       "  return static_cast<T>(cast_from_half<float>(val));\n"
       "}\n")
open(p, "w").write(t.replace(anchor, anchor + add))
PY
  # 5. Kokkos Kernels spmv cuSPARSE TPL: CUSPARSE_MV_ALG_DEFAULT and
  #    CUSPARSE_CSRMV_ALG2 were removed in cuSPARSE 12 (CUDA 12); their
  #    replacements are CUSPARSE_SPMV_ALG_DEFAULT and CUSPARSE_SPMV_CSR_ALG2.
  python3 - "$WORK/src/kokkos-kernels/src/impl/tpls/KokkosSparse_spmv_tpl_spec_decl.hpp" <<'PY'
import sys
p = sys.argv[1]; t = open(p).read()
n1, n2 = t.count("CUSPARSE_MV_ALG_DEFAULT"), t.count("CUSPARSE_CSRMV_ALG2")
if n1 != 2 or n2 != 1:
    sys.exit("bootstrap-kokkos: KokkosSparse_spmv_tpl_spec_decl.hpp layout changed (%d, %d)" % (n1, n2))
t = t.replace("CUSPARSE_MV_ALG_DEFAULT", "DLM_CUSPARSE_SPMV_ALG_DEFAULT")
t = t.replace("CUSPARSE_CSRMV_ALG2", "DLM_CUSPARSE_SPMV_ALG_MERGE")
anchor = "#if defined(CUSPARSE_VERSION) && (10300 <= CUSPARSE_VERSION)\n"
i = t.index(anchor)
defs = ("#if defined(CUSPARSE_VERSION) && (12000 <= CUSPARSE_VERSION)\n"
        "#define DLM_CUSPARSE_SPMV_ALG_DEFAULT CUSPARSE_SPMV_ALG_DEFAULT\n"
        "#define DLM_CUSPARSE_SPMV_ALG_MERGE CUSPARSE_SPMV_CSR_ALG2\n"
        "#else\n"
        "#define DLM_CUSPARSE_SPMV_ALG_DEFAULT CUSPARSE_MV_ALG_DEFAULT\n"
        "#define DLM_CUSPARSE_SPMV_ALG_MERGE CUSPARSE_CSRMV_ALG2\n"
        "#endif\n")
open(p, "w").write(t[:i] + defs + t[i:])
PY
