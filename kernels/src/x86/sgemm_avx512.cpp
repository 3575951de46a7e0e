// fp32 GEMM micro-kernel, AVX-512: 8 rows × 32 columns (16 accumulators).
#include <immintrin.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 32, kMr = 8;

template <int M>
void tile(const float* x, int ldx, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  __m512 c0[M], c1[M];
  unroll<M>([&](auto r) {
    c0[r] = accumulate ? _mm512_loadu_ps(acc + r * ldacc) : _mm512_setzero_ps();
    c1[r] = accumulate ? _mm512_loadu_ps(acc + r * ldacc + 16) : _mm512_setzero_ps();
  });
  for (int kk = 0; kk < k_count; ++kk) {
    const __m512 w0 = _mm512_loadu_ps(w + kk * kNr);
    const __m512 w1 = _mm512_loadu_ps(w + kk * kNr + 16);
    unroll<M>([&](auto r) {
      const __m512 xv = _mm512_set1_ps(x[r * ldx + kk]);
      c0[r] = _mm512_fmadd_ps(xv, w0, c0[r]);
      c1[r] = _mm512_fmadd_ps(xv, w1, c1[r]);
    });
  }
  unroll<M>([&](auto r) {
    _mm512_storeu_ps(acc + r * ldacc, c0[r]);
    _mm512_storeu_ps(acc + r * ldacc + 16, c1[r]);
  });
}

void stile_avx512(const float* x, int ldx, int m, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const SKernel kSKernelAvx512 = {kMr, {kNr, 1}, stile_avx512};

}  // namespace pointact::kernels::internal
