// The flow's start noise: a deterministic standard normal stream per (seed, chunk sequence number), so a
// run can be replayed bit for bit (tests, benchmarks against the same noise) without allocating.
#pragma once

#include <cstddef>
#include <cstdint>

namespace pointact::pipeline {

/// Fills out[n] with N(0, 1) samples (splitmix64 → Box-Muller) for chunk `seq` under `seed`.
void fill_flow_noise(std::uint64_t seed, std::uint64_t seq, float* out, std::size_t n);

}  // namespace pointact::pipeline
