// aarch64 probe dispatch and the bandwidth reader (baseline NEON).
#include <arm_neon.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

void fma_neon_loop(std::int64_t iterations) {
  float32x4_t acc[24];
  unroll<24>([&](auto j) { acc[j] = vdupq_n_f32(static_cast<float>(j)); });
  const float32x4_t x = vdupq_n_f32(1.0f), y = vdupq_n_f32(1e-7f);
  for (std::int64_t i = 0; i < iterations; ++i) {
    unroll<24>([&](auto j) { acc[j] = vfmaq_f32(acc[j], x, y); });
  }
  float32x4_t s = acc[0];
  for (int j = 1; j < 24; ++j) s = vaddq_f32(s, acc[j]);
  volatile float sink = vaddvq_f32(s);
  (void)sink;
}

PeakLoop fp32_loop_for(kernels::Isa isa) {
  switch (isa) {
    case kernels::Isa::kScalar:
      return {};
    default:
      return {fma_neon_loop, 24 * 4, "fmla v.4s"};
  }
}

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

std::uint64_t read_sum_4_streams(const std::uint64_t* p, std::size_t words) {
  const std::size_t q = words / 4 / 8 * 8;  // 64-byte lines per stream
  const std::uint64_t* a = p;
  const std::uint64_t* b = p + q;
  const std::uint64_t* c = p + 2 * q;
  const std::uint64_t* d = p + 3 * q;
  constexpr std::size_t kAhead = 64;  // words: 512 bytes ahead in each stream
  uint64x2_t s0 = vdupq_n_u64(0), s1 = s0, s2 = s0, s3 = s0;
  for (std::size_t i = 0; i + 8 <= q; i += 8) {
    __builtin_prefetch(a + i + kAhead, 0, 3);
    __builtin_prefetch(b + i + kAhead, 0, 3);
    __builtin_prefetch(c + i + kAhead, 0, 3);
    __builtin_prefetch(d + i + kAhead, 0, 3);
    for (std::size_t j = 0; j < 8; j += 2) {
      s0 = vaddq_u64(s0, vld1q_u64(a + i + j));
      s1 = vaddq_u64(s1, vld1q_u64(b + i + j));
      s2 = vaddq_u64(s2, vld1q_u64(c + i + j));
      s3 = vaddq_u64(s3, vld1q_u64(d + i + j));
    }
  }
  std::uint64_t out = vaddvq_u64(vaddq_u64(vaddq_u64(s0, s1), vaddq_u64(s2, s3)));
  for (std::size_t i = 4 * q; i < words; ++i) out += p[i];
  return out;
}

std::uint64_t read_sum_nontemporal(const std::uint64_t* p, std::size_t words) {
  constexpr std::size_t kAhead = 128;  // words: 1 KiB ahead
  uint64x2_t s0 = vdupq_n_u64(0), s1 = s0, s2 = s0, s3 = s0;
  std::size_t i = 0;
  for (; i + 8 <= words; i += 8) {
    __builtin_prefetch(p + i + kAhead, 0, 0);  // PLDL1STRM: streaming, not kept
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
