# kernels/: quantised SIMD compute for the action head. One file per micro-kernel and ISA, each compiled
# with its own flags, behind one dispatch table (src/common/dispatch.cpp). Depends on libc only.
set(_common
  src/common/isa.cpp src/common/thread_pool.cpp src/common/dispatch.cpp src/common/qgemm.cpp src/common/qffn.cpp
  src/common/wgemm.cpp src/common/sgemm.cpp src/common/ops.cpp src/common/attention.cpp
  src/common/elementwise_portable.cpp src/ref/kernels_scalar.cpp src/ref/ops_ref.cpp)

# GCC-only flags (clang builds the fuzz preset; scripts/lint.sh drops them for clang-tidy): the vectoriser's
# cost model, GCC 12's false -Wmaybe-uninitialized in its own AVX-512 headers, and -fno-tree-pre below.
set(_vec "-fno-trapping-math")
set(_no_maybe "")
set(_ew "${_vec}")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(_vec "-fvect-cost-model=dynamic;-fno-trapping-math")
  set(_no_maybe "-Wno-maybe-uninitialized")
  # The portable and AVX2 element-wise builds also without GCC 12's partial-redundancy elimination: it
  # moves the division of x / (1 + e^…) into exp_approx's clamped arms, where e^… folds to a constant, so
  # the vectorised GELU and SiLU divide twice or more per vector where the source divides once. Measured
  # on the AMD EPYC of bench/README, GELU over 17 × 64: 5.8 → 1.9 ns per element portable (SSE2), 2.7 →
  # 0.79 with AVX2; NEON's loop has half the fdiv (counted, not timed). The files' other loops with AVX2,
  # in the head's profile (1 thread, warm): attention 19.4–19.6 → 19.5–19.9 ms, norms 2.5–2.6 → 2.6–2.7,
  # the GEMM epilogues inside q/k/v/o 261 → 259 and the feed-forward 683 → 671. Not for AVX-512, where
  # GELU measured 0.39 → 0.42. The same operations, so the same bits.
  set(_ew "${_vec};-fno-tree-pre")
endif()

if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_isa_sources
    src/x86/quantize_avx2.cpp src/x86/quantize_avx512.cpp src/x86/qgemm_avx2.cpp src/x86/wgemm_avx2.cpp
    src/x86/sgemm_avx2.cpp src/x86/qgemm_avxvnni.cpp src/x86/qgemm_avx512vnni.cpp src/x86/wgemm_avx512.cpp src/x86/sgemm_avx512.cpp
    src/x86/elementwise_avx2.cpp src/x86/elementwise_avx512.cpp)
  set_source_files_properties(src/x86/quantize_avx2.cpp src/x86/qgemm_avx2.cpp src/x86/wgemm_avx2.cpp
    src/x86/sgemm_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/x86/qgemm_avxvnni.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mavxvnni")
  # No -mfma for the element-wise files: their loops are plain C, and fused multiply-adds would change the
  # bits (contraction is off anyway; this keeps it so even if a flag changes).
  set_source_files_properties(src/x86/elementwise_avx2.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx2;${_ew}")
  set_source_files_properties(src/x86/elementwise_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;${_vec};${_no_maybe}")
  set_source_files_properties(src/x86/qgemm_avx512vnni.cpp src/x86/wgemm_avx512.cpp src/x86/sgemm_avx512.cpp
    src/x86/quantize_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512vnni;-mfma;${_no_maybe}")
  # -Wno-maybe-uninitialized: GCC 12's own AVX-512 headers trip it (_mm512_undefined_* in the masked
  # builtins, GCC bug 105593); our code in these files is still checked by every other warning.
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(_isa_sources
    src/arm/qgemm_neon.cpp src/arm/qgemm_neondot.cpp src/arm/qgemm_neoni8mm.cpp src/arm/wgemm_neon.cpp
    src/arm/sgemm_neon.cpp)
  set_source_files_properties(src/arm/qgemm_neondot.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod")
  set_source_files_properties(src/arm/qgemm_neoni8mm.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod+i8mm")
else()
  message(FATAL_ERROR "kernels: unsupported processor ${CMAKE_SYSTEM_PROCESSOR} (x86_64 or aarch64)")
endif()

pointact_library(kernels SOURCES ${_common} ${_isa_sources})
target_include_directories(kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Kernels are always optimised (also in Debug test builds, whose exhaustive shape sweeps would crawl at
# -O0); -O2 comes after the build type's flags, so it wins. Contraction stays off (ISO C++ mode) so the
# fp32 epilogues are identical on every path.
target_compile_options(kernels PRIVATE -O2 -ffp-contract=off)
# The portable loops (epilogues, norms, the baseline element-wise build) need the vectoriser's full cost
# model: GCC 12's -O2 only vectorises loops without a remainder. -fno-trapping-math lets it if-convert the
# clamps and selects; no result changes (FP exception flags are never read).
set_source_files_properties(src/common/qgemm.cpp src/common/wgemm.cpp src/common/sgemm.cpp src/common/ops.cpp
  PROPERTIES COMPILE_OPTIONS "${_vec}")
set_source_files_properties(src/common/elementwise_portable.cpp PROPERTIES COMPILE_OPTIONS "${_ew}")
find_package(Threads REQUIRED)
target_link_libraries(kernels PUBLIC Threads::Threads)
