// int8 GEMM micro-kernel, AVX-512 VNNI (vpdpbusd on zmm): 12 rows × 32 columns, k in groups of 4.
// 24 independent accumulators cover vpdpbusd's 4-cycle latency at 2 per cycle. Activations are u8
// (q + 128); the driver subtracts 128 · Σw per column.
#include <immintrin.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 32, kKr = 4, kMr = 12;
constexpr int kPrefetchSteps = 64;  // 8 KiB ahead

template <int M>
void tile(const std::int8_t* a, int lda, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
          bool accumulate) {
  __m512i c0[M], c1[M];
  unroll<M>([&](auto r) {
    c0[r] = accumulate ? _mm512_loadu_si512(acc + r * ldacc) : _mm512_setzero_si512();
    c1[r] = accumulate ? _mm512_loadu_si512(acc + r * ldacc + 16) : _mm512_setzero_si512();
  });
  for (int s = 0; s < k_steps; ++s) {
    const __m512i w0 = _mm512_loadu_si512(w + s * kNr * kKr);
    const __m512i w1 = _mm512_loadu_si512(w + s * kNr * kKr + 64);
    // Weights stream from DRAM in the head (1 GB per step): fetch a few steps ahead, or the hardware
    // prefetcher alone leaves the loop waiting (measured 10 → see bench/README.md). Prefetch never faults.
    _mm_prefetch(reinterpret_cast<const char*>(w + (s + kPrefetchSteps) * kNr * kKr), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(w + (s + kPrefetchSteps) * kNr * kKr + 64), _MM_HINT_T0);
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const __m512i av = _mm512_set1_epi32(a4);
      c0[r] = _mm512_dpbusd_epi32(c0[r], av, w0);
      c1[r] = _mm512_dpbusd_epi32(c1[r], av, w1);
    });
  }
  unroll<M>([&](auto r) {
    _mm512_storeu_si512(acc + r * ldacc, c0[r]);
    _mm512_storeu_si512(acc + r * ldacc + 16, c1[r]);
  });
}

void qtile_avx512vnni(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                      int ldacc, bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(a, lda, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelAvx512Vnni = {kMr, {kNr, kKr}, true, qtile_avx512vnni, quantize_avx2_u8};

}  // namespace pointact::kernels::internal
