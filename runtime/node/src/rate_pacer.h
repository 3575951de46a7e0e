// When the control loop ticks next: on a fixed grid (fixed_rate; a late tick is not made up), or back to
// back while moving, waiting a period when blocked rather than spinning on missing inputs.
#pragma once

#include <atomic>
#include <cstdint>

namespace pointact::node {

class RatePacer {
 public:
  RatePacer(double rate_hz, bool fixed_rate);
  /// Sleeps until the next tick is due (returns early when *stop becomes true).
  void wait_next(bool moved, const std::atomic<bool>* stop);

 private:
  std::int64_t period_ns_;
  bool fixed_;
  std::int64_t next_ns_;
};

}  // namespace pointact::node
