// Row quantisation fp32 → int8 with AVX2; bit-identical to quantize_rows_portable.
#include <immintrin.h>

#include <cmath>
#include <cstring>

#include "common/ukernels.h"
#include "x86_kernels.h"

namespace pointact::kernels::internal {
namespace {

// The row's max |x| over k floats; 0 for an all-NaN or empty row.
inline float row_abs_max(const float* xr, int k) {
  const __m256 sign_mask = _mm256_set1_ps(-0.0f);
  // max(|x|, acc): vmaxps returns its second operand when either is NaN, so a NaN never wins, exactly
  // as the portable `|x| > amax ? |x| : amax`; two accumulators halve the dependent chain.
  __m256 vmax = _mm256_setzero_ps(), vmax1 = _mm256_setzero_ps();
  int c = 0;
  for (; c + 16 <= k; c += 16) {
    vmax = _mm256_max_ps(_mm256_andnot_ps(sign_mask, _mm256_loadu_ps(xr + c)), vmax);
    vmax1 = _mm256_max_ps(_mm256_andnot_ps(sign_mask, _mm256_loadu_ps(xr + c + 8)), vmax1);
  }
  for (; c + 8 <= k; c += 8) vmax = _mm256_max_ps(_mm256_andnot_ps(sign_mask, _mm256_loadu_ps(xr + c)), vmax);
  vmax = _mm256_max_ps(vmax, vmax1);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, vmax);
  float amax = 0;
  for (float l : lanes) amax = l > amax ? l : amax;
  for (; c < k; ++c) amax = std::fabs(xr[c]) > amax ? std::fabs(xr[c]) : amax;
  return amax;
}

// k floats of one row → bytes, with the row's inverse scale.
template <bool kOffset>
inline void quantize_row(const float* xr, int k, float inv, std::int8_t* qr) {
  const __m256 vinv = _mm256_set1_ps(inv);
  const __m256 lo = _mm256_set1_ps(-127.0f), hi = _mm256_set1_ps(127.0f);
  int c = 0;
  for (; c + 8 <= k; c += 8) {
    __m256 q =
        _mm256_round_ps(_mm256_mul_ps(_mm256_loadu_ps(xr + c), vinv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    q = _mm256_and_ps(q, _mm256_cmp_ps(q, q, _CMP_ORD_Q));  // NaN → 0, as the portable quantiser
    q = _mm256_min_ps(_mm256_max_ps(q, lo), hi);
    __m256i qi = _mm256_cvtps_epi32(q);
    if (kOffset) qi = _mm256_add_epi32(qi, _mm256_set1_epi32(128));
    // Narrow 8 × int32 to bytes (values fit in 8 bits either way).
    const __m256i bytes =
        _mm256_shuffle_epi8(qi, _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 4, 8,
                                                 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1));
    const std::uint32_t lo4 = static_cast<std::uint32_t>(_mm256_extract_epi32(bytes, 0));
    const std::uint32_t hi4 = static_cast<std::uint32_t>(_mm256_extract_epi32(bytes, 4));
    std::memcpy(qr + c, &lo4, 4);
    std::memcpy(qr + c + 4, &hi4, 4);
  }
  for (; c < k; ++c) {
    float q = std::nearbyint(xr[c] * inv);
    q = q > 127.0f ? 127.0f : (q < -127.0f ? -127.0f : q);
    if (q != q) q = 0.0f;
    const int qi = static_cast<int>(q) + (kOffset ? 128 : 0);
    qr[c] = static_cast<std::int8_t>(static_cast<std::uint8_t>(qi));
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

template <bool kOffset>
void quantize_slice(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq) {
  for (int r = 0; r < m; ++r) {
    quantize_row<kOffset>(x + static_cast<std::size_t>(r) * ldx, k, quant_inverse(amax[r]),
                          data + static_cast<std::size_t>(r) * ldq);
  }
}

}  // namespace

void quantize_avx2_s8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows<false>(x, m, k, ldx, data, k_padded, scale);
}
void quantize_avx2_u8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows<true>(x, m, k, ldx, data, k_padded, scale);
}
void row_abs_max_avx2(const float* x, int m, int k, int ldx, float* amax) {
  for (int r = 0; r < m; ++r) amax[r] = row_abs_max(x + static_cast<std::size_t>(r) * ldx, k);
}
void quantize_slice_avx2_s8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq) {
  quantize_slice<false>(x, m, k, ldx, amax, data, ldq);
}
void quantize_slice_avx2_u8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq) {
  quantize_slice<true>(x, m, k, ldx, amax, data, ldq);
}

}  // namespace pointact::kernels::internal
