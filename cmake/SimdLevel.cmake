# The instruction set of the build: x86-64-v3 (AVX2, FMA, BMI2) when the compiler takes it and this machine runs it,
# else the compiler's default (x86-64: SSE2 only). Eigen's products use 4-double AVX2/FMA kernels with v3: the VIO
# filters run about 1.7-2x as fast (BENCHMARKS.md). One fixed level rather than -march=native, so that every
# machine with AVX2 computes the same bits (a run's digest is the same on all of them).
# -DCOOPNAV_X86_64_V3=OFF builds the portable baseline.
option(COOPNAV_X86_64_V3 "Build for x86-64-v3 (AVX2, FMA) when this machine supports it" ON)

include(CheckCXXCompilerFlag)
set(COOPNAV_SIMD_LEVEL "baseline")
if(COOPNAV_X86_64_V3 AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  check_cxx_compiler_flag("-march=x86-64-v3" COOPNAV_COMPILER_HAS_V3)
  if(COOPNAV_COMPILER_HAS_V3)
    # Does this machine execute it? (A build machine without AVX2 keeps the baseline.)
    set(_probe ${CMAKE_BINARY_DIR}/cpu_probe_v3.cpp)
    file(WRITE ${_probe} "int main() { __builtin_cpu_init(); return (__builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi2\") && __builtin_cpu_supports(\"avx\")) ? 0 : 1; }\n")
    try_run(_v3_runs _v3_compiles ${CMAKE_BINARY_DIR}/cpu_probe_v3 ${_probe})
    if(_v3_compiles AND _v3_runs EQUAL 0)
      set(COOPNAV_SIMD_LEVEL "x86-64-v3")
      add_compile_options(-march=x86-64-v3)
    endif()
  endif()
endif()
message(STATUS "coopnav: instruction set ${COOPNAV_SIMD_LEVEL}")
