// fp32 GEMM micro-kernel, NEON: 4 rows × 16 columns (16 accumulators).
#include <arm_neon.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kMr = 4;

template <int M>
void tile(const float* x, int ldx, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  float32x4_t c[M][4];
  unroll<M>([&](auto r) {
    unroll<4>([&](auto q) { c[r][q] = accumulate ? vld1q_f32(acc + r * ldacc + 4 * q) : vdupq_n_f32(0); });
  });
  for (int kk = 0; kk < k_count; ++kk) {
    const float* wk = w + kk * kNr;
    const float32x4_t w0 = vld1q_f32(wk), w1 = vld1q_f32(wk + 4), w2 = vld1q_f32(wk + 8), w3 = vld1q_f32(wk + 12);
    unroll<M>([&](auto r) {
      const float xv = x[r * ldx + kk];
      c[r][0] = vfmaq_n_f32(c[r][0], w0, xv);
      c[r][1] = vfmaq_n_f32(c[r][1], w1, xv);
      c[r][2] = vfmaq_n_f32(c[r][2], w2, xv);
      c[r][3] = vfmaq_n_f32(c[r][3], w3, xv);
    });
  }
  unroll<M>([&](auto r) { unroll<4>([&](auto q) { vst1q_f32(acc + r * ldacc + 4 * q, c[r][q]); }); });
}

void stile_neon(const float* x, int ldx, int m, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const SKernel kSKernelNeon = {kMr, {kNr, 1}, stile_neon};

}  // namespace pointact::kernels::internal
