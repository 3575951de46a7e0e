// fp32 GEMM micro-kernel, AVX2 + FMA: 6 rows × 16 columns (12 accumulators).
#include <immintrin.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kMr = 6;

template <int M>
void tile(const float* x, int ldx, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  __m256 c0[M], c1[M];
  unroll<M>([&](auto r) {
    c0[r] = accumulate ? _mm256_loadu_ps(acc + r * ldacc) : _mm256_setzero_ps();
    c1[r] = accumulate ? _mm256_loadu_ps(acc + r * ldacc + 8) : _mm256_setzero_ps();
  });
  for (int kk = 0; kk < k_count; ++kk) {
    const __m256 w0 = _mm256_loadu_ps(w + kk * kNr);
    const __m256 w1 = _mm256_loadu_ps(w + kk * kNr + 8);
    unroll<M>([&](auto r) {
      const __m256 xv = _mm256_broadcast_ss(x + r * ldx + kk);
      c0[r] = _mm256_fmadd_ps(xv, w0, c0[r]);
      c1[r] = _mm256_fmadd_ps(xv, w1, c1[r]);
    });
  }
  unroll<M>([&](auto r) {
    _mm256_storeu_ps(acc + r * ldacc, c0[r]);
    _mm256_storeu_ps(acc + r * ldacc + 8, c1[r]);
  });
}

void stile_avx2(const float* x, int ldx, int m, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const SKernel kSKernelAvx2 = {kMr, {kNr, 1}, stile_avx2};

}  // namespace pointact::kernels::internal
