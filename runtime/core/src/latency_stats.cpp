#include "pointact/core/latency_stats.h"

#include <algorithm>

#include "pointact/core/percentile.h"

namespace pointact::core {

void LatencyStats::add(std::int64_t ns) {
  ring_[static_cast<std::size_t>(total_ % kWindow)] = ns;
  ++total_;
}

std::int64_t LatencyStats::percentile(double p) const {
  const int n = static_cast<int>(std::min<std::int64_t>(total_, kWindow));
  if (n == 0) return 0;
  std::copy_n(ring_.begin(), n, scratch_.begin());
  return percentile_in_place(scratch_.data(), static_cast<std::size_t>(n), p);
}

}  // namespace pointact::core
