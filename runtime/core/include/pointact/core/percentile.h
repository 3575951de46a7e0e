// The one percentile definition of pointact: nearest rank, p in [0, 100] (the smallest sample with at
// least p % of the samples at or below it). Health, the benchmarks and the rig's report all use it, so
// a "p99" means the same everywhere. Allocation-free: it reorders the caller's array.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace pointact::core {

/// Percentile `p` (0..100) of values[0, n), reordering them; T{} when n == 0.
template <class T>
T percentile_in_place(T* values, std::size_t n, double p) {
  if (n == 0) return T{};
  const auto k = static_cast<long long>(std::ceil(p / 100.0 * static_cast<double>(n))) - 1;
  const auto rank = static_cast<std::size_t>(std::clamp<long long>(k, 0, static_cast<long long>(n) - 1));
  std::nth_element(values, values + rank, values + n);
  return values[rank];
}

}  // namespace pointact::core
