// Latency summaries for benchmark reports: nearest-rank percentiles over a set of samples.
#pragma once

#include <algorithm>
#include <vector>

#include "pointact/core/percentile.h"

namespace pointact::bench {

struct Summary {
  int n = 0;
  double p50 = 0, p90 = 0, p99 = 0, mean = 0, min = 0, max = 0;
};

/// Nearest-rank percentiles (core/percentile.h); with 30 samples p99 is the maximum.
inline Summary summarize(std::vector<double> v) {
  Summary s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.p50 = core::percentile_in_place(v.data(), v.size(), 50);
  s.p90 = core::percentile_in_place(v.data(), v.size(), 90);
  s.p99 = core::percentile_in_place(v.data(), v.size(), 99);
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  double sum = 0;
  for (const double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

}  // namespace pointact::bench
