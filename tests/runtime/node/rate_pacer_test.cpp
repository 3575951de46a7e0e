// The control loop's pacing: fixed_rate keeps a grid and never bursts to catch up; back_to_back ticks
// again at once after motion but still leaves the minimum gap, so SCHED_FIFO never starves DDS.
#include "rate_pacer.h"

#include <gtest/gtest.h>

namespace pointact::node {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(RatePacer, FixedRateKeepsItsGridAndDoesNotMakeUpLateTicks) {
  RatePacer p(10, /*fixed_rate=*/true);
  const std::int64_t t0 = p.next_due_ns(true, 0);  // the grid starts where the constructor read the clock
  EXPECT_EQ(p.next_due_ns(true, t0 + 30 * kMs), t0 + 100 * kMs);
  EXPECT_EQ(p.next_due_ns(false, t0 + 130 * kMs), t0 + 200 * kMs);
  // 350 ms late: the next tick is as soon as allowed, not three ticks in a row.
  const std::int64_t late = t0 + 550 * kMs;
  EXPECT_EQ(p.next_due_ns(true, late), late + kMinTickGapNs);
  EXPECT_EQ(p.next_due_ns(true, late + kMinTickGapNs + 10 * kMs), late + kMinTickGapNs + 100 * kMs);
}

TEST(RatePacer, BackToBackLeavesTheMinimumGapAfterMotionAndAPeriodWhenBlocked) {
  RatePacer p(10, /*fixed_rate=*/false);
  const std::int64_t now = 1'000 * kMs;
  EXPECT_EQ(p.next_due_ns(true, now), now + kMinTickGapNs);
  EXPECT_GE(kMinTickGapNs, 1 * kMs);
  // Blocked (no motion): a period after the last due time, so missing inputs are not polled in a spin.
  EXPECT_EQ(p.next_due_ns(false, now + 5 * kMs), now + kMinTickGapNs + 100 * kMs);
}

}  // namespace
}  // namespace pointact::node
