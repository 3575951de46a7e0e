// int8 GEMM micro-kernel, Armv8.0 NEON (no dot product): 4 rows × 8 columns, k in groups of 4.
// s8 × s8 → s16 products (vmull, |q| ≤ 127 so no overflow) pairwise-accumulated into s32 (vpadal).
#include <arm_neon.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 8, kKr = 4, kMr = 4;

void quantize_neon(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows_portable(x, m, k, ldx, data, k_padded, scale, false);
}

template <int M>
void tile(const std::int8_t* a, int lda, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
          bool accumulate) {
  // Per row: pairs of partial sums for columns 0–1, 2–3, 4–5, 6–7.
  int32x4_t p[M][4];
  unroll<M>([&](auto r) { unroll<4>([&](auto q) { p[r][q] = vdupq_n_s32(0); }); });
  for (int s = 0; s < k_steps; ++s) {
    const int8x16_t w0 = vld1q_s8(w + s * kNr * kKr);       // columns 0–3
    const int8x16_t w1 = vld1q_s8(w + s * kNr * kKr + 16);  // columns 4–7
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const int8x16_t av = vreinterpretq_s8_s32(vdupq_n_s32(a4));
      p[r][0] = vpadalq_s16(p[r][0], vmull_s8(vget_low_s8(av), vget_low_s8(w0)));
      p[r][1] = vpadalq_s16(p[r][1], vmull_high_s8(av, w0));
      p[r][2] = vpadalq_s16(p[r][2], vmull_s8(vget_low_s8(av), vget_low_s8(w1)));
      p[r][3] = vpadalq_s16(p[r][3], vmull_high_s8(av, w1));
    });
  }
  unroll<M>([&](auto r) {
    // [c0a c0b c1a c1b] + [c2a c2b c3a c3b] → [c0 c1 c2 c3]
    int32x4_t lo = vpaddq_s32(p[r][0], p[r][1]);
    int32x4_t hi = vpaddq_s32(p[r][2], p[r][3]);
    std::int32_t* out = acc + static_cast<std::size_t>(r) * ldacc;
    if (accumulate) {
      lo = vaddq_s32(lo, vld1q_s32(out));
      hi = vaddq_s32(hi, vld1q_s32(out + 4));
    }
    vst1q_s32(out, lo);
    vst1q_s32(out + 4, hi);
  });
}

void qtile_neon(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
                bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(a, lda, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelNeon = {
    kMr, {kNr, kKr}, false, qtile_neon, quantize_neon, row_abs_max_portable, quantize_slice_portable_s8};

}  // namespace pointact::kernels::internal
