// Weight-only int8 GEMV/GEMM micro-kernel, AVX2 + FMA: 2 rows × 16 columns; two k-parity accumulator
// sets per row so the FMA chain is not latency-bound at M = 1.
#include <immintrin.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kMr = 2;

inline void load_w(const std::int8_t* w, __m256* lo, __m256* hi) {
  const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(w));
  *lo = _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(b));
  *hi = _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_srli_si128(b, 8)));
}

template <int M>
void tile(const float* x, int ldx, const std::int8_t* w, int k_count, float* acc, int ldacc, bool accumulate) {
  __m256 e0[M], e1[M], o0[M], o1[M];
  unroll<M>([&](auto r) {
    e0[r] = accumulate ? _mm256_loadu_ps(acc + r * ldacc) : _mm256_setzero_ps();
    e1[r] = accumulate ? _mm256_loadu_ps(acc + r * ldacc + 8) : _mm256_setzero_ps();
    o0[r] = _mm256_setzero_ps();
    o1[r] = _mm256_setzero_ps();
  });
  int kk = 0;
  for (; kk + 2 <= k_count; kk += 2) {
    __m256 a0, a1, b0, b1;
    load_w(w + kk * kNr, &a0, &a1);
    load_w(w + (kk + 1) * kNr, &b0, &b1);
    unroll<M>([&](auto r) {
      const __m256 xe = _mm256_broadcast_ss(x + r * ldx + kk);
      const __m256 xo = _mm256_broadcast_ss(x + r * ldx + kk + 1);
      e0[r] = _mm256_fmadd_ps(xe, a0, e0[r]);
      e1[r] = _mm256_fmadd_ps(xe, a1, e1[r]);
      o0[r] = _mm256_fmadd_ps(xo, b0, o0[r]);
      o1[r] = _mm256_fmadd_ps(xo, b1, o1[r]);
    });
  }
  if (kk < k_count) {
    __m256 a0, a1;
    load_w(w + kk * kNr, &a0, &a1);
    unroll<M>([&](auto r) {
      const __m256 xe = _mm256_broadcast_ss(x + r * ldx + kk);
      e0[r] = _mm256_fmadd_ps(xe, a0, e0[r]);
      e1[r] = _mm256_fmadd_ps(xe, a1, e1[r]);
    });
  }
  unroll<M>([&](auto r) {
    _mm256_storeu_ps(acc + r * ldacc, _mm256_add_ps(e0[r], o0[r]));
    _mm256_storeu_ps(acc + r * ldacc + 8, _mm256_add_ps(e1[r], o1[r]));
  });
}

void wtile_avx2(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const WKernel kWKernelAvx2 = {kMr, {kNr, 1}, wtile_avx2};

}  // namespace pointact::kernels::internal
