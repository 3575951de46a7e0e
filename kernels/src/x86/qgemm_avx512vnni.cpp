// int8 GEMM micro-kernel, AVX-512 VNNI (vpdpbusd on zmm): 6 rows × 64 columns, k in groups of 4.
// 24 independent accumulators cover vpdpbusd's latency at 2 per cycle, and each broadcast activation
// feeds 4 of them: 10 loads per 24 vpdpbusd, where 12 × 32 needed 14 per 24 (measured on the Xeon of
// bench/README, weights in L2, M = 17: 75 % of the int8 peak against 59 %; M = 51: 74 % against 51 %).
// Activations are u8 (q + 128); the driver subtracts 128 · Σw per column.
// Two tables, one tile: the streamed weights prefetched with T0 (into every cache level) or NTA
// (non-temporal), picked by CPU vendor in dispatch.cpp; the hint changes no result. On the AMD EPYC
// (Zen 5) of bench/README, 32 FFN-shaped GEMM pairs streaming 600 MB from DRAM ran with NTA at 401
// against 377 GMAC/s (M = 17) and 397 against 302 (M = 51) on 1 thread, 797 against 767 (M = 17) on 2,
// and the head's chunk 3.5–8.5 % faster (chunk-by-chunk A/B). On the Xeon of bench/README NTA had
// measured much slower, so every other vendor keeps T0.
#include <immintrin.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 64, kKr = 4, kMr = 6, kZ = kNr / 16;

template <int M, bool kNta>
void tile(const std::int8_t* a, int lda, const std::int8_t* w, int k_steps, std::int32_t* acc, int /*ldacc*/,
          bool accumulate, const std::int8_t* pf, const std::int8_t* pf_end) {
  __m512i c[M][kZ];
  unroll<M>([&](auto r) {
    unroll<kZ>(
        [&](auto z) { c[r][z] = accumulate ? _mm512_loadu_si512(acc + r * kNr + z * 16) : _mm512_setzero_si512(); });
  });
  // The tile's share of lines, issued evenly over its k steps: a step issues one whenever its running
  // credit (lines per step, in units of 1 / k_steps) reaches a whole line. At M = 17 a share is 85 or 86
  // lines over 64 steps; rounding up to 2 per step issued them all in the first two thirds of the tile.
  // The head's chunk, that against this alternating chunk by chunk: 1.008 and 1.015 faster on 1 thread,
  // 1.006 and 1.010 on 2 (AMD EPYC of bench/README). Issuing the next block's lines all in the first
  // row tile measured 17–20 % slower, and every second line (the other left to the hardware) 16–20 %.
  const int lines = pf < pf_end ? static_cast<int>((pf_end - pf + 63) / 64) : 0;
  int credit = 0;
  for (int s = 0; s < k_steps; ++s) {
    __m512i wv[kZ];
    unroll<kZ>([&](auto z) { wv[z] = _mm512_loadu_si512(w + (s * kZ + z) * 64); });
    // Weights stream from DRAM in the head (about 1 GB per Euler step). The driver hands each row tile
    // its share of a later block, so the requests are spread evenly over the work instead of all
    // coming from the first tile (and repeated, already in flight, by the others).
    for (credit += lines; credit >= k_steps && pf < pf_end; credit -= k_steps, pf += 64) {
      // Both spelled as _mm_prefetch: __builtin_prefetch here put GCC 12's accumulators on the stack.
      _mm_prefetch(reinterpret_cast<const char*>(pf), kNta ? _MM_HINT_NTA : _MM_HINT_T0);
    }
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const __m512i av = _mm512_set1_epi32(a4);
      unroll<kZ>([&](auto z) { c[r][z] = _mm512_dpbusd_epi32(c[r][z], av, wv[z]); });
    });
  }
  unroll<M>([&](auto r) { unroll<kZ>([&](auto z) { _mm512_storeu_si512(acc + r * kNr + z * 16, c[r][z]); }); });
}

template <bool kNta>
void qtile_avx512vnni(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                      int ldacc, bool accumulate, const std::int8_t* pf, const std::int8_t* pf_end) {
  with_rows<kMr>(
      m, [&](auto rows) { tile<decltype(rows)::value, kNta>(a, lda, w, k_steps, acc, ldacc, accumulate, pf, pf_end); });
}

}  // namespace

extern const QKernel kQKernelAvx512Vnni = {
    kMr, {kNr, kKr}, true, qtile_avx512vnni<false>, quantize_avx512_u8, row_abs_max_avx512, quantize_slice_avx512_u8};
extern const QKernel kQKernelAvx512VnniNta = {
    kMr, {kNr, kKr}, true, qtile_avx512vnni<true>, quantize_avx512_u8, row_abs_max_avx512, quantize_slice_avx512_u8};

}  // namespace pointact::kernels::internal
