// Latency percentiles over the most recent samples, in fixed storage: add() is O(1) and allocation-free
// on the control thread; percentiles sort a copy into a second fixed array.
#pragma once

#include <array>
#include <cstdint>

namespace pointact::core {

class LatencyStats {
 public:
  static constexpr int kWindow = 1024;
  void add(std::int64_t ns);
  std::int64_t count() const { return total_; }
  /// Percentile (0..100) in ns over the last min(count, kWindow) samples; 0 when there are none.
  std::int64_t percentile(double p) const;
  void clear() { total_ = 0; }

 private:
  std::array<std::int64_t, kWindow> ring_{};
  mutable std::array<std::int64_t, kWindow> scratch_{};
  std::int64_t total_ = 0;
};

}  // namespace pointact::core
