// aarch64 probe dispatch and the bandwidth reader (baseline NEON).
#include <arm_neon.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

PeakLoop peak_loop_for(kernels::Isa isa) {
  switch (isa) {
    case kernels::Isa::kNeonI8mm:
      return {peak_smmla_loop, 24 * 32, "smmla"};
    case kernels::Isa::kNeonDot:
      return {peak_sdot_loop, 24 * 16, "sdot"};
    default:
      return {};
  }
}

std::uint64_t read_sum(const std::uint64_t* p, std::size_t words) {
  uint64x2_t s0 = vdupq_n_u64(0), s1 = s0, s2 = s0, s3 = s0;
  std::size_t i = 0;
  for (; i + 8 <= words; i += 8) {
    s0 = vaddq_u64(s0, vld1q_u64(p + i));
    s1 = vaddq_u64(s1, vld1q_u64(p + i + 2));
    s2 = vaddq_u64(s2, vld1q_u64(p + i + 4));
    s3 = vaddq_u64(s3, vld1q_u64(p + i + 6));
  }
  std::uint64_t out = vaddvq_u64(vaddq_u64(vaddq_u64(s0, s1), vaddq_u64(s2, s3)));
  for (; i < words; ++i) out += p[i];
  return out;
}

}  // namespace pointact::bench
