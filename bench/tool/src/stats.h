// Latency summaries for benchmark reports: nearest-rank percentiles over a set of samples.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace pointact::bench {

struct Summary {
  int n = 0;
  double p50 = 0, p90 = 0, p99 = 0, mean = 0, min = 0, max = 0;
};

/// Nearest-rank percentiles (the sample at rank ceil(p·n)); with 30 samples p99 is the maximum.
inline Summary summarize(std::vector<double> v) {
  Summary s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto rank = [&v](double p) {
    const int k = static_cast<int>(std::ceil(p * static_cast<double>(v.size())));
    return v[static_cast<std::size_t>(std::clamp(k, 1, static_cast<int>(v.size())) - 1)];
  };
  s.p50 = rank(0.50);
  s.p90 = rank(0.90);
  s.p99 = rank(0.99);
  s.min = v.front();
  s.max = v.back();
  double sum = 0;
  for (const double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

}  // namespace pointact::bench
