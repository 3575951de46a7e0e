// Throughput loop for VEX vpdpbusd ymm (AVX-VNNI): 12 independent accumulators.
#include <immintrin.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

void peak_avxvnni_loop(std::int64_t iterations) {
  __m256i acc[12];
  // Distinct start values: identical accumulators would be merged by the compiler.
  unroll<sizeof(acc) / sizeof(acc[0])>([&](auto j) { acc[j] = _mm256_set1_epi32(j); });
  const __m256i x = _mm256_set1_epi32(0x01020304), y = _mm256_set1_epi32(0x05060708);
  for (std::int64_t i = 0; i < iterations; ++i) {
    unroll<12>([&](auto j) { acc[j] = _mm256_dpbusd_avx_epi32(acc[j], x, y); });
  }
  __m256i s = acc[0];
  for (int j = 1; j < 12; ++j) s = _mm256_add_epi32(s, acc[j]);
  volatile int sink = _mm256_extract_epi32(s, 0);
  (void)sink;
}

}  // namespace pointact::bench
