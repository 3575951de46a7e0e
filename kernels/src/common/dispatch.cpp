// The one place that maps an ISA level to its micro-kernels. Kernels never probe the CPU themselves.
#include "ukernels.h"

namespace pointact::kernels::internal {

extern const QKernel kQKernelScalar;
extern const ElementwiseKernel kElementwisePortable;
extern const WKernel kWKernelScalar;
extern const SKernel kSKernelScalar;
#if defined(__x86_64__)
extern const QKernel kQKernelAvx2, kQKernelAvxVnni, kQKernelAvx512Vnni, kQKernelAvx512VnniNta;
extern const WKernel kWKernelAvx2, kWKernelAvx512;
extern const SKernel kSKernelAvx2, kSKernelAvx512;
extern const ElementwiseKernel kElementwiseAvx2, kElementwiseAvx512;
#elif defined(__aarch64__)
extern const QKernel kQKernelNeon, kQKernelNeonDot, kQKernelNeonI8mm;
extern const WKernel kWKernelNeon;
extern const SKernel kSKernelNeon;
#endif

const QKernel* qkernel(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return &kQKernelScalar;
#if defined(__x86_64__)
    case Isa::kAvx2:
      return &kQKernelAvx2;
    case Isa::kAvxVnni:
      return &kQKernelAvxVnni;
    case Isa::kAvx512Vnni: {
      // The same tile with the weights' prefetch non-temporal where that measured faster (AMD; the
      // reasons and figures in qgemm_avx512vnni.cpp). The hint changes no result.
      static const bool nta = detect_cpu_vendor() == CpuVendor::kAmd;
      return nta ? &kQKernelAvx512VnniNta : &kQKernelAvx512Vnni;
    }
#elif defined(__aarch64__)
    case Isa::kNeon:
      return &kQKernelNeon;
    case Isa::kNeonDot:
      return &kQKernelNeonDot;
    case Isa::kNeonI8mm:
      return &kQKernelNeonI8mm;
#endif
    default:
      return nullptr;
  }
}

const WKernel* wkernel(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return &kWKernelScalar;
#if defined(__x86_64__)
    case Isa::kAvx2:
    case Isa::kAvxVnni:
      return &kWKernelAvx2;  // no int8 dot product in this op: same as AVX2
    case Isa::kAvx512Vnni:
      return &kWKernelAvx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
    case Isa::kNeonDot:
    case Isa::kNeonI8mm:
      return &kWKernelNeon;
#endif
    default:
      return nullptr;
  }
}

const SKernel* skernel(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return &kSKernelScalar;
#if defined(__x86_64__)
    case Isa::kAvx2:
    case Isa::kAvxVnni:
      return &kSKernelAvx2;
    case Isa::kAvx512Vnni:
      return &kSKernelAvx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
    case Isa::kNeonDot:
    case Isa::kNeonI8mm:
      return &kSKernelNeon;
#endif
    default:
      return nullptr;
  }
}

const ElementwiseKernel* ekernel(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
    case Isa::kAvxVnni:
      return &kElementwiseAvx2;
    case Isa::kAvx512Vnni:
      return &kElementwiseAvx512;
#endif
    default:
      return &kElementwisePortable;  // aarch64: NEON is the baseline the portable build targets
  }
}

}  // namespace pointact::kernels::internal
