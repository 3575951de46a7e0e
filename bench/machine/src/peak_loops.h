// Internal to the probe: per-ISA throughput loops (one translation unit each, with its own flags).
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/isa.h"

namespace pointact::bench {

using PeakFn = void (*)(std::int64_t iterations);
struct PeakLoop {
  PeakFn fn = nullptr;
  std::int64_t macs_per_iteration = 0;
  const char* instruction = "";
};

PeakLoop peak_loop_for(kernels::Isa isa);
/// The fp32 fused multiply-add loop of `isa` (macs_per_iteration counts one FMA lane as one MAC).
PeakLoop fp32_loop_for(kernels::Isa isa);

// One per ISA file, compiled with that ISA's flags.
void peak_vnni512_loop(std::int64_t iterations);
void peak_avxvnni_loop(std::int64_t iterations);
void peak_avx2_loop(std::int64_t iterations);
void peak_sdot_loop(std::int64_t iterations);
void peak_smmla_loop(std::int64_t iterations);
void fma512_loop(std::int64_t iterations);
void fma256_loop(std::int64_t iterations);
void fma_neon_loop(std::int64_t iterations);

/// Sums `words` 64-bit words with wide loads; returns the sum so the reads cannot be elided.
std::uint64_t read_sum(const std::uint64_t* p, std::size_t words);
/// The same sum reading four quarters of the range at once, each with a software prefetch ahead (more
/// streams in flight than one hardware prefetcher keeps).
std::uint64_t read_sum_4_streams(const std::uint64_t* p, std::size_t words);
/// The same sum with a non-temporal prefetch ahead of each load (no cache pollution: PREFETCHNTA on
/// x86, PLDL1STRM on Arm).
std::uint64_t read_sum_nontemporal(const std::uint64_t* p, std::size_t words);

}  // namespace pointact::bench
