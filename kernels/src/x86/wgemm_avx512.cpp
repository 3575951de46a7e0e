// Weight-only int8 GEMV/GEMM micro-kernel, AVX-512: 4 rows × 16 columns, four k-residue accumulators
// per row (16 independent FMA chains), so M = 1 streams weights at memory speed.
#include <immintrin.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kMr = 4, kSplit = 4;
// 4 KiB ahead: on this Xeon M = 1 on 2 threads streamed 14 GB/s without it, 19 with it (128 rows: 12,
// 512 rows: 19.5; a 75 MB cycling set of 3072 × 1536 layers).
constexpr int kPrefetchRows = 256;

inline __m512 load_w(const std::int8_t* w) {
  return _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w))));
}

template <int M>
void tile(const float* x, int ldx, const std::int8_t* w, int k_count, float* acc, int ldacc, bool accumulate) {
  __m512 c[M][kSplit];
  unroll<M>([&](auto r) {
    unroll<kSplit>([&](auto s) { c[r][s] = _mm512_setzero_ps(); });
    if (accumulate) c[r][0] = _mm512_loadu_ps(acc + r * ldacc);
  });
  int kk = 0;
  for (; kk + kSplit <= k_count; kk += kSplit) {
    // One cache line per kSplit rows (64 bytes), kPrefetchRows ahead: the weights stream from DRAM and the
    // hardware prefetcher alone leaves the loop waiting. Prefetch never faults past the end.
    _mm_prefetch(reinterpret_cast<const char*>(w + (kk + kPrefetchRows) * kNr), _MM_HINT_T0);
    unroll<kSplit>([&](auto s) {
      const __m512 wf = load_w(w + (kk + s) * kNr);
      // unroll, not a loop: a runtime row index put c[][] on the stack (M = 4 ran 3x slower than M = 2).
      unroll<M>([&](auto r) { c[r][s] = _mm512_fmadd_ps(_mm512_set1_ps(x[r * ldx + kk + s]), wf, c[r][s]); });
    });
  }
  for (; kk < k_count; ++kk) {
    const __m512 wf = load_w(w + kk * kNr);
    unroll<M>([&](auto r) { c[r][0] = _mm512_fmadd_ps(_mm512_set1_ps(x[r * ldx + kk]), wf, c[r][0]); });
  }
  unroll<M>([&](auto r) {
    _mm512_storeu_ps(acc + r * ldacc, _mm512_add_ps(_mm512_add_ps(c[r][0], c[r][1]), _mm512_add_ps(c[r][2], c[r][3])));
  });
}

void wtile_avx512(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                  bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const WKernel kWKernelAvx512 = {kMr, {kNr, 1}, wtile_avx512};

}  // namespace pointact::kernels::internal
