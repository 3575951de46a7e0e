#include "pointact/core/latency_stats.h"

#include <algorithm>
#include <cmath>

namespace pointact::core {

void LatencyStats::add(std::int64_t ns) {
  ring_[static_cast<std::size_t>(total_ % kWindow)] = ns;
  ++total_;
}

std::int64_t LatencyStats::percentile(double p) const {
  const int n = static_cast<int>(std::min<std::int64_t>(total_, kWindow));
  if (n == 0) return 0;
  std::copy_n(ring_.begin(), n, scratch_.begin());
  // Nearest-rank percentile: the smallest sample with at least p % of the samples at or below it.
  const int rank = std::clamp(static_cast<int>(std::ceil(p / 100.0 * n)) - 1, 0, n - 1);
  std::nth_element(scratch_.begin(), scratch_.begin() + rank, scratch_.begin() + n);
  return scratch_[static_cast<std::size_t>(rank)];
}

}  // namespace pointact::core
