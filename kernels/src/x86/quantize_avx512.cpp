// Row quantisation fp32 → int8 with AVX-512: 16 floats per instruction, masked tails, and the absolute
// maximum over two accumulators instead of one dependent chain. Bit-identical to quantize_rows_portable
// (the same multiply, round-half-even, NaN → 0 and clamp per element, the same scalar scale and inverse).
// qlinear runs it before every W8A8 GEMM (on a pool, each thread over its share of the rows): at M = 17,
// K = 1536 the AVX2 quantiser took 9.4 µs on the Xeon of bench/README.
#include <immintrin.h>

#include "common/ukernels.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

// max(|x|, acc): vmaxps returns its second operand when either is NaN, so a NaN never wins, exactly as
// the portable `|x| > amax ? |x| : amax`.
inline __m512 abs_max(__m512 x, __m512 acc) { return _mm512_max_ps(_mm512_abs_ps(x), acc); }

template <bool kOffset>
inline __m512i quantize16(__m512 x, __m512 inv) {
  __m512 q = _mm512_roundscale_ps(_mm512_mul_ps(x, inv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  q = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(q, q, _CMP_ORD_Q), q);  // NaN → 0
  q = _mm512_min_ps(_mm512_max_ps(q, _mm512_set1_ps(-127.0f)), _mm512_set1_ps(127.0f));
  __m512i qi = _mm512_cvtps_epi32(q);  // exact: q is an integer in [−127, 127]
  if (kOffset) qi = _mm512_add_epi32(qi, _mm512_set1_epi32(128));
  return qi;
}

// The row's max |x| over k floats; 0 for an all-NaN or empty row.
inline float row_abs_max(const float* xr, int k) {
  const int tail = k % 16;
  const __mmask16 tail_mask = static_cast<__mmask16>((1u << tail) - 1u);
  __m512 m0 = _mm512_setzero_ps(), m1 = _mm512_setzero_ps();
  int c = 0;
  for (; c + 32 <= k; c += 32) {
    m0 = abs_max(_mm512_loadu_ps(xr + c), m0);
    m1 = abs_max(_mm512_loadu_ps(xr + c + 16), m1);
  }
  for (; c + 16 <= k; c += 16) m0 = abs_max(_mm512_loadu_ps(xr + c), m0);
  if (tail != 0) m0 = abs_max(_mm512_maskz_loadu_ps(tail_mask, xr + c), m0);  // masked lanes read as 0
  return _mm512_reduce_max_ps(_mm512_max_ps(m0, m1));
}

// k floats of one row → bytes, with the row's inverse scale.
template <bool kOffset>
inline void quantize_row(const float* xr, int k, float inv, std::int8_t* qr) {
  const int tail = k % 16;
  const __mmask16 tail_mask = static_cast<__mmask16>((1u << tail) - 1u);
  const __m512 vinv = _mm512_set1_ps(inv);
  int c = 0;
  for (; c + 16 <= k; c += 16) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(qr + c),
                     _mm512_cvtepi32_epi8(quantize16<kOffset>(_mm512_loadu_ps(xr + c), vinv)));
  }
  if (tail != 0) {
    _mm512_mask_cvtepi32_storeu_epi8(qr + c, tail_mask,
                                     quantize16<kOffset>(_mm512_maskz_loadu_ps(tail_mask, xr + c), vinv));
  }
}

template <bool kOffset>
void quantize_rows(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  for (int r = 0; r < m; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    std::int8_t* qr = data + static_cast<std::size_t>(r) * k_padded;
    const float amax = row_abs_max(xr, k);
    scale[r] = amax / 127.0f;
    quantize_row<kOffset>(xr, k, quant_inverse(amax), qr);
    for (int c = k; c < k_padded; ++c) qr[c] = kOffset ? static_cast<std::int8_t>(0x80) : 0;
  }
}

}  // namespace

void quantize_avx512_u8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows<true>(x, m, k, ldx, data, k_padded, scale);
}
void row_abs_max_avx512(const float* x, int m, int k, int ldx, float* amax) {
  for (int r = 0; r < m; ++r) amax[r] = row_abs_max(x + static_cast<std::size_t>(r) * ldx, k);
}
void quantize_slice_avx512_u8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq) {
  for (int r = 0; r < m; ++r) {
    quantize_row<true>(x + static_cast<std::size_t>(r) * ldx, k, quant_inverse(amax[r]),
                       data + static_cast<std::size_t>(r) * ldq);
  }
}

}  // namespace pointact::kernels::internal
