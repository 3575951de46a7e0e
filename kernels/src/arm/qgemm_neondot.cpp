// int8 GEMM micro-kernel, Armv8.2 dotprod (sdot): 4 rows × 16 columns, k in groups of 4; one 16-byte
// activation load per row covers four k groups through the lane-indexed sdot.
#include <arm_neon.h>

#include <cstring>

#include "common/ukernels.h"
#include "common/unroll.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kNr = 16, kKr = 4, kMr = 4;

void quantize_neondot(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows_portable(x, m, k, ldx, data, k_padded, scale, false);
}

template <int M>
void tile(const std::int8_t* a, int lda, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
          bool accumulate) {
  int32x4_t c[M][4];
  unroll<M>([&](auto r) {
    unroll<4>([&](auto q) {
      c[r][q] = accumulate ? vld1q_s32(acc + static_cast<std::size_t>(r) * ldacc + 4 * q) : vdupq_n_s32(0);
    });
  });
  int s = 0;
  for (; s + 4 <= k_steps; s += 4) {
    int8x16_t av[M];
    unroll<M>([&](auto r) { av[r] = vld1q_s8(a + static_cast<std::size_t>(r) * lda + s * kKr); });
#define POINTACT_SDOT_STEP(LANE)                                    \
  {                                                                 \
    const std::int8_t* ws = w + (s + LANE) * kNr * kKr;             \
    const int8x16_t w0 = vld1q_s8(ws), w1 = vld1q_s8(ws + 16);      \
    const int8x16_t w2 = vld1q_s8(ws + 32), w3 = vld1q_s8(ws + 48); \
    unroll<M>([&](auto r) {                                         \
      c[r][0] = vdotq_laneq_s32(c[r][0], w0, av[r], LANE);          \
      c[r][1] = vdotq_laneq_s32(c[r][1], w1, av[r], LANE);          \
      c[r][2] = vdotq_laneq_s32(c[r][2], w2, av[r], LANE);          \
      c[r][3] = vdotq_laneq_s32(c[r][3], w3, av[r], LANE);          \
    });                                                             \
  }
    POINTACT_SDOT_STEP(0)
    POINTACT_SDOT_STEP(1)
    POINTACT_SDOT_STEP(2)
    POINTACT_SDOT_STEP(3)
#undef POINTACT_SDOT_STEP
  }
  for (; s < k_steps; ++s) {
    const std::int8_t* ws = w + s * kNr * kKr;
    const int8x16_t w0 = vld1q_s8(ws), w1 = vld1q_s8(ws + 16), w2 = vld1q_s8(ws + 32), w3 = vld1q_s8(ws + 48);
    unroll<M>([&](auto r) {
      std::int32_t a4;
      std::memcpy(&a4, a + static_cast<std::size_t>(r) * lda + s * kKr, 4);
      const int8x16_t av = vreinterpretq_s8_s32(vdupq_n_s32(a4));
      c[r][0] = vdotq_s32(c[r][0], w0, av);
      c[r][1] = vdotq_s32(c[r][1], w1, av);
      c[r][2] = vdotq_s32(c[r][2], w2, av);
      c[r][3] = vdotq_s32(c[r][3], w3, av);
    });
  }
  unroll<M>([&](auto r) {
    unroll<4>([&](auto q) { vst1q_s32(acc + static_cast<std::size_t>(r) * ldacc + 4 * q, c[r][q]); });
  });
}

void qtile_neondot(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                   int ldacc, bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  with_rows<kMr>(m, [&](auto rows) { tile<decltype(rows)::value>(a, lda, w, k_steps, acc, ldacc, accumulate); });
}

}  // namespace

extern const QKernel kQKernelNeonDot = {
    kMr, {kNr, kKr}, false, qtile_neondot, quantize_neondot, row_abs_max_portable, quantize_slice_portable_s8};

}  // namespace pointact::kernels::internal
