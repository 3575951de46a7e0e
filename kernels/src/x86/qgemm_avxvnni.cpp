// int8 GEMM micro-kernel, AVX-VNNI (VEX vpdpbusd on ymm): 6 rows × 16 columns, k in groups of 4.
// Activations are u8 (q + 128); the driver subtracts 128 · Σw per column.
#include <immintrin.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kKr = 4, kMr = 6;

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
  for (int s = 0; s < k_steps; ++s) {
    const __m256i w0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + s * kNr * kKr));
    const __m256i w1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + s * kNr * kKr + 32));
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const __m256i av = _mm256_set1_epi32(a4);
      c0[r] = _mm256_dpbusd_avx_epi32(c0[r], av, w0);
      c1[r] = _mm256_dpbusd_avx_epi32(c1[r], av, w1);
    });
  }
  unroll<M>([&](auto r) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc + r * ldacc), c0[r]);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc + r * ldacc + 8), c1[r]);
  });
}

void qtile_avxvnni(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                   int ldacc, bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(a, lda, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelAvxVnni = {
    kMr, {kNr, kKr}, true, qtile_avxvnni, quantize_avx2_u8, row_abs_max_avx2, quantize_slice_avx2_u8};

}  // namespace pointact::kernels::internal
