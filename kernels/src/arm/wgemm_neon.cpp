// Weight-only int8 GEMV/GEMM micro-kernel, NEON: 2 rows × 16 columns, two k-parity accumulator sets.
#include <arm_neon.h>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kMr = 2;

inline void load_w(const std::int8_t* w, float32x4_t out[4]) {
  const int8x16_t b = vld1q_s8(w);
  const int16x8_t lo = vmovl_s8(vget_low_s8(b)), hi = vmovl_high_s8(b);
  out[0] = vcvtq_f32_s32(vmovl_s16(vget_low_s16(lo)));
  out[1] = vcvtq_f32_s32(vmovl_high_s16(lo));
  out[2] = vcvtq_f32_s32(vmovl_s16(vget_low_s16(hi)));
  out[3] = vcvtq_f32_s32(vmovl_high_s16(hi));
}

template <int M>
void tile(const float* x, int ldx, const std::int8_t* w, int k_count, float* acc, int ldacc, bool accumulate) {
  float32x4_t e[M][4], o[M][4];
  unroll<M>([&](auto r) {
    unroll<4>([&](auto q) {
      e[r][q] = accumulate ? vld1q_f32(acc + r * ldacc + 4 * q) : vdupq_n_f32(0);
      o[r][q] = vdupq_n_f32(0);
    });
  });
  int kk = 0;
  for (; kk + 2 <= k_count; kk += 2) {
    float32x4_t we[4], wo[4];
    load_w(w + kk * kNr, we);
    load_w(w + (kk + 1) * kNr, wo);
    unroll<M>([&](auto r) {
      const float xe = x[r * ldx + kk], xo = x[r * ldx + kk + 1];
      unroll<4>([&](auto q) {
        e[r][q] = vfmaq_n_f32(e[r][q], we[q], xe);
        o[r][q] = vfmaq_n_f32(o[r][q], wo[q], xo);
      });
    });
  }
  if (kk < k_count) {
    float32x4_t we[4];
    load_w(w + kk * kNr, we);
    unroll<M>([&](auto r) { unroll<4>([&](auto q) { e[r][q] = vfmaq_n_f32(e[r][q], we[q], x[r * ldx + kk]); }); });
  }
  unroll<M>(
      [&](auto r) { unroll<4>([&](auto q) { vst1q_f32(acc + r * ldacc + 4 * q, vaddq_f32(e[r][q], o[r][q])); }); });
}

void wtile_neon(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                bool accumulate) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(x, ldx, w, k_count, acc, ldacc, accumulate); });
}

}  // namespace

extern const WKernel kWKernelNeon = {kMr, {kNr, 1}, wtile_neon};

}  // namespace pointact::kernels::internal
