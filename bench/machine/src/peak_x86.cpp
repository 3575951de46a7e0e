// x86 probe dispatch, the AVX2 int8 sequence loop and the bandwidth reader (AVX2: every x86 target has it).
#include <immintrin.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

void peak_avx2_loop(std::int64_t iterations) {
  // vpmaddubsw + vpmaddwd + vpaddd: the AVX2 int8 path's inner sequence (32 MAC per 3 instructions).
  __m256i acc[8];
  // Distinct start values: identical accumulators would be merged by the compiler.
  unroll<sizeof(acc) / sizeof(acc[0])>([&](auto j) { acc[j] = _mm256_set1_epi32(j); });
  const __m256i x = _mm256_set1_epi8(3), y = _mm256_set1_epi8(5), ones = _mm256_set1_epi16(1);
  for (std::int64_t i = 0; i < iterations; ++i) {
    unroll<8>([&](auto j) { acc[j] = _mm256_add_epi32(acc[j], _mm256_madd_epi16(_mm256_maddubs_epi16(x, y), ones)); });
  }
  __m256i s = acc[0];
  for (int j = 1; j < 8; ++j) s = _mm256_add_epi32(s, acc[j]);
  volatile int sink = _mm256_extract_epi32(s, 0);
  (void)sink;
}

void fma256_loop(std::int64_t iterations) {
  __m256 acc[12];
  unroll<12>([&](auto j) { acc[j] = _mm256_set1_ps(static_cast<float>(j)); });
  const __m256 x = _mm256_set1_ps(1.0f), y = _mm256_set1_ps(1e-7f);
  for (std::int64_t i = 0; i < iterations; ++i) {
    unroll<12>([&](auto j) { acc[j] = _mm256_fmadd_ps(x, y, acc[j]); });
    __asm__ volatile("" : "+x"(acc[0]), "+x"(acc[1]), "+x"(acc[2]), "+x"(acc[3]), "+x"(acc[4]), "+x"(acc[5]));
  }
  __m256 s = acc[0];
  for (int j = 1; j < 12; ++j) s = _mm256_add_ps(s, acc[j]);
  volatile float sink = _mm256_cvtss_f32(s);
  (void)sink;
}

PeakLoop fp32_loop_for(kernels::Isa isa) {
  switch (isa) {
    case kernels::Isa::kAvx512Vnni:
      return {fma512_loop, 24 * 16, "vfmadd231ps zmm"};
    case kernels::Isa::kAvxVnni:
    case kernels::Isa::kAvx2:
      return {fma256_loop, 12 * 8, "vfmadd231ps ymm"};
    default:
      return {};
  }
}

PeakLoop peak_loop_for(kernels::Isa isa) {
  switch (isa) {
    case kernels::Isa::kAvx512Vnni:
      return {peak_vnni512_loop, 24 * 64, "vpdpbusd zmm"};
    case kernels::Isa::kAvxVnni:
      return {peak_avxvnni_loop, 12 * 32, "vpdpbusd ymm (AVX-VNNI)"};
    case kernels::Isa::kAvx2:
      return {peak_avx2_loop, 8 * 32, "vpmaddubsw+vpmaddwd ymm"};
    default:
      return {};
  }
}

std::uint64_t read_sum(const std::uint64_t* p, std::size_t words) {
  __m256i s0 = _mm256_setzero_si256(), s1 = s0, s2 = s0, s3 = s0;
  std::size_t i = 0;
  for (; i + 16 <= words; i += 16) {
    s0 = _mm256_add_epi64(s0, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i)));
    s1 = _mm256_add_epi64(s1, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i + 4)));
    s2 = _mm256_add_epi64(s2, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i + 8)));
    s3 = _mm256_add_epi64(s3, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i + 12)));
  }
  const __m256i s = _mm256_add_epi64(_mm256_add_epi64(s0, s1), _mm256_add_epi64(s2, s3));
  std::uint64_t out = static_cast<std::uint64_t>(_mm256_extract_epi64(s, 0) + _mm256_extract_epi64(s, 1) +
                                                 _mm256_extract_epi64(s, 2) + _mm256_extract_epi64(s, 3));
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
  __m256i s0 = _mm256_setzero_si256(), s1 = s0, s2 = s0, s3 = s0;
  for (std::size_t i = 0; i + 8 <= q; i += 8) {
    _mm_prefetch(reinterpret_cast<const char*>(a + i + kAhead), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(b + i + kAhead), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(c + i + kAhead), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(d + i + kAhead), _MM_HINT_T0);
    s0 = _mm256_add_epi64(s0, _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i)),
                                               _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i + 4))));
    s1 = _mm256_add_epi64(s1, _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + i)),
                                               _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + i + 4))));
    s2 = _mm256_add_epi64(s2, _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + i)),
                                               _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + i + 4))));
    s3 = _mm256_add_epi64(s3, _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + i)),
                                               _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + i + 4))));
  }
  const __m256i s = _mm256_add_epi64(_mm256_add_epi64(s0, s1), _mm256_add_epi64(s2, s3));
  std::uint64_t out = static_cast<std::uint64_t>(_mm256_extract_epi64(s, 0) + _mm256_extract_epi64(s, 1) +
                                                 _mm256_extract_epi64(s, 2) + _mm256_extract_epi64(s, 3));
  for (std::size_t i = 4 * q; i < words; ++i) out += p[i];
  return out;
}

std::uint64_t read_sum_nontemporal(const std::uint64_t* p, std::size_t words) {
  constexpr std::size_t kAhead = 128;  // words: 1 KiB ahead
  __m256i s0 = _mm256_setzero_si256(), s1 = s0;
  std::size_t i = 0;
  for (; i + 8 <= words; i += 8) {
    _mm_prefetch(reinterpret_cast<const char*>(p + i + kAhead), _MM_HINT_NTA);
    s0 = _mm256_add_epi64(s0, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i)));
    s1 = _mm256_add_epi64(s1, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i + 4)));
  }
  const __m256i s = _mm256_add_epi64(s0, s1);
  std::uint64_t out = static_cast<std::uint64_t>(_mm256_extract_epi64(s, 0) + _mm256_extract_epi64(s, 1) +
                                                 _mm256_extract_epi64(s, 2) + _mm256_extract_epi64(s, 3));
  for (; i < words; ++i) out += p[i];
  return out;
}

}  // namespace pointact::bench
