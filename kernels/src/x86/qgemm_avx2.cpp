// int8 GEMM micro-kernel, AVX2: 4 rows × 16 columns, k in groups of 4. No VNNI, so s8 × s8 products use
// the sign trick (|a| as u8, sign(w, a) as s8) into vpmaddubsw, exact because |a|, |w| ≤ 127.
#include <immintrin.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kKr = 4, kMr = 4;

template <int M>
void tile(const std::int8_t* a, int lda, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
          bool accumulate) {
  __m256i c0[M], c1[M];
  unroll<M>([&](auto r) {
    if (accumulate) {
      c0[r] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(acc + r * ldacc));
      c1[r] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(acc + r * ldacc + 8));
    } else {
      c0[r] = _mm256_setzero_si256();
      c1[r] = _mm256_setzero_si256();
    }
  });
  const __m256i ones = _mm256_set1_epi16(1);
  for (int s = 0; s < k_steps; ++s) {
    const __m256i w0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + s * kNr * kKr));
    const __m256i w1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + s * kNr * kKr + 32));
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const __m256i av = _mm256_set1_epi32(a4);
      const __m256i aa = _mm256_abs_epi8(av);
      const __m256i p0 = _mm256_madd_epi16(_mm256_maddubs_epi16(aa, _mm256_sign_epi8(w0, av)), ones);
      const __m256i p1 = _mm256_madd_epi16(_mm256_maddubs_epi16(aa, _mm256_sign_epi8(w1, av)), ones);
      c0[r] = _mm256_add_epi32(c0[r], p0);
      c1[r] = _mm256_add_epi32(c1[r], p1);
    });
  }
  unroll<M>([&](auto r) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc + r * ldacc), c0[r]);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc + r * ldacc + 8), c1[r]);
  });
}

void qtile_avx2(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
                bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(a, lda, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelAvx2 = {
    kMr, {kNr, kKr}, false, qtile_avx2, quantize_avx2_s8, row_abs_max_avx2, quantize_slice_avx2_s8};

}  // namespace pointact::kernels::internal
