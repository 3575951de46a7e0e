// When the control loop ticks next: on a fixed grid (fixed_rate; a late tick is not made up), or back to
// back while moving, waiting a period when blocked rather than spinning on missing inputs.
#pragma once

#include <atomic>
#include <cstdint>

namespace pointact::node {

/// Even back to back, the control thread sleeps this long between ticks. Under SCHED_FIFO it outranks
/// Cyclone's receive threads; a loop that never blocks would starve them on its cores, and the robot
/// state and features it waits for would never arrive (they would go stale: no motion, never a chunk).
inline constexpr std::int64_t kMinTickGapNs = 2'000'000;

class RatePacer {
 public:
  RatePacer(double rate_hz, bool fixed_rate);
  /// When the tick after one that ended at `now_ns` is due (`moved`: that tick published motion).
  std::int64_t next_due_ns(bool moved, std::int64_t now_ns);
  /// Sleeps until the next tick is due (returns early when *stop becomes true).
  void wait_next(bool moved, const std::atomic<bool>* stop);

 private:
  std::int64_t period_ns_;
  bool fixed_;
  std::int64_t next_ns_;
};

}  // namespace pointact::node
