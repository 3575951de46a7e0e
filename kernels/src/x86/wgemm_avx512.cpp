// Weight-only int8 GEMV/GEMM micro-kernel, AVX-512: 4 rows × 64 columns (one cache line of weights per k),
// 16 independent FMA chains. Each weight vector feeds every row and each broadcast activation 4 columns
// vectors: 8 loads per 16 FMAs, where 4 × 16 with four k-residue chains needed 5 per 4 (the AdaLN
// regressions at M = 4 ran at 23 GB/s on one thread of the AMD EPYC of bench/README, load-bound).
#include <immintrin.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 64, kMr = 4, kZ = kNr / 16;
// Rows of the panel (64 bytes each) to prefetch ahead: the weights stream from DRAM and the hardware
// prefetcher alone leaves the loop waiting. Prefetch never faults past the end.
constexpr int kPrefetchRows = 128;

inline __m512 load_w(const std::int8_t* w) {
  return _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w))));
}

template <int M>
void tile(const float* x, int ldx, const std::int8_t* w, int k_count, float* acc, int ldacc, bool accumulate) {
  __m512 c[M][kZ];
  unroll<M>([&](auto r) { unroll<kZ>([&](auto z) { c[r][z] = _mm512_setzero_ps(); }); });
  if (accumulate) {  // (a ternary per accumulator kept them on the stack through the loop)
    unroll<M>([&](auto r) { unroll<kZ>([&](auto z) { c[r][z] = _mm512_loadu_ps(acc + r * ldacc + z * 16); }); });
  }
  for (int kk = 0; kk < k_count; ++kk) {
    const std::int8_t* wk = w + static_cast<std::ptrdiff_t>(kk) * kNr;
    _mm_prefetch(reinterpret_cast<const char*>(wk + kPrefetchRows * kNr), _MM_HINT_T0);
    __m512 wf[kZ];
    unroll<kZ>([&](auto z) { wf[z] = load_w(wk + z * 16); });
    // unroll, not a loop: a runtime row index puts c[][] on the stack.
    unroll<M>([&](auto r) {
      const __m512 xv = _mm512_set1_ps(x[r * ldx + kk]);
      unroll<kZ>([&](auto z) { c[r][z] = _mm512_fmadd_ps(xv, wf[z], c[r][z]); });
    });
  }
  unroll<M>([&](auto r) { unroll<kZ>([&](auto z) { _mm512_storeu_ps(acc + r * ldacc + z * 16, c[r][z]); }); });
}

void wtile_avx512(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                  bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const WKernel kWKernelAvx512 = {kMr, {kNr, 1}, wtile_avx512};

}  // namespace pointact::kernels::internal
