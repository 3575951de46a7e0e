# kernels/: quantised SIMD compute (int8 GEMM/GEMV, fp32 reference ops, norms, attention), one file per
# micro-kernel and ISA behind one dispatch table. Depends on libc only. Filled by the kernels issue;
# nothing is built here yet.
