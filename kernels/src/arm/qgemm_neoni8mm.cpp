// int8 GEMM micro-kernel, Armv8.6 i8mm (smmla): 8 rows × 8 columns, k in groups of 8. smmla multiplies a
// 2×8 block of two activation rows by an 8×2 block of two weight columns into a 2×2 int32 tile.
#include <arm_neon.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 8, kKr = 8, kMr = 8;

void quantize_neoni8mm(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows_portable(x, m, k, ldx, data, k_padded, scale, false);
}

// P = number of row pairs; the last pair's second row repeats its first when m is odd (not stored).
template <int P>
void tile(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
          bool accumulate) {
  int32x4_t c[P][4];
  const std::int8_t* rows[2 * P];
  unroll<2 * P>([&](auto r) { rows[r] = a + static_cast<std::size_t>(r < m ? r : m - 1) * lda; });
  unroll<P>([&](auto p) { unroll<4>([&](auto q) { c[p][q] = vdupq_n_s32(0); }); });
  for (int s = 0; s < k_steps; ++s) {
    const std::int8_t* ws = w + s * kNr * kKr;
    const int8x16_t w0 = vld1q_s8(ws), w1 = vld1q_s8(ws + 16), w2 = vld1q_s8(ws + 32), w3 = vld1q_s8(ws + 48);
    unroll<P>([&](auto p) {
      const int8x16_t ap = vcombine_s8(vld1_s8(rows[2 * p] + s * kKr), vld1_s8(rows[2 * p + 1] + s * kKr));
      c[p][0] = vmmlaq_s32(c[p][0], ap, w0);
      c[p][1] = vmmlaq_s32(c[p][1], ap, w1);
      c[p][2] = vmmlaq_s32(c[p][2], ap, w2);
      c[p][3] = vmmlaq_s32(c[p][3], ap, w3);
    });
  }
  unroll<P>([&](auto p) {
    unroll<4>([&](auto q) {
      // c = [r0·c0, r0·c1, r1·c0, r1·c1] for columns 2q, 2q + 1.
      const int r0 = 2 * p, r1 = 2 * p + 1;
      std::int32_t* o0 = acc + static_cast<std::size_t>(r0) * ldacc + 2 * q;
      int32x2_t v0 = vget_low_s32(c[p][q]);
      if (accumulate) v0 = vadd_s32(v0, vld1_s32(o0));
      vst1_s32(o0, v0);
      if (r1 < m) {
        std::int32_t* o1 = acc + static_cast<std::size_t>(r1) * ldacc + 2 * q;
        int32x2_t v1 = vget_high_s32(c[p][q]);
        if (accumulate) v1 = vadd_s32(v1, vld1_s32(o1));
        vst1_s32(o1, v1);
      }
    });
  });
}

void qtile_neoni8mm(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                    int ldacc, bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  with_rows<kMr / 2>((m + 1) / 2,
                     [&](auto pairs) { tile<decltype(pairs)::value>(a, lda, m, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelNeonI8mm = {
    kMr, {kNr, kKr}, false, qtile_neoni8mm, quantize_neoni8mm, row_abs_max_portable, quantize_slice_portable_s8};

}  // namespace pointact::kernels::internal
