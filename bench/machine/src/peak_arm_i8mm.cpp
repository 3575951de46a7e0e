// Throughput loop for smmla: 24 independent accumulators.
#include <arm_neon.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

void peak_smmla_loop(std::int64_t iterations) {
  int32x4_t acc[24];
  // Distinct start values: identical accumulators would be merged by the compiler.
  unroll<24>([&](auto j) { acc[j] = vdupq_n_s32(j); });
  const int8x16_t x = vdupq_n_s8(3), y = vdupq_n_s8(5);
  for (std::int64_t i = 0; i < iterations; ++i) {
    unroll<24>([&](auto j) { acc[j] = vmmlaq_s32(acc[j], x, y); });
  }
  int32x4_t s = acc[0];
  for (int j = 1; j < 24; ++j) s = vaddq_s32(s, acc[j]);
  volatile int sink = vaddvq_s32(s);
  (void)sink;
}

}  // namespace pointact::bench
