#include <gtest/gtest.h>

#include <thread>

#include "pointact/core/latency_stats.h"
#include "pointact/core/triple_buffer.h"

namespace pointact::core {
namespace {

TEST(TripleBuffer, ConsumerSeesOnlyTheNewestAndOnlyOnce) {
  TripleBuffer<int> tb;
  EXPECT_FALSE(tb.update());
  tb.back() = 1;
  tb.publish();
  tb.back() = 2;
  tb.publish();
  ASSERT_TRUE(tb.update());
  EXPECT_EQ(tb.front(), 2);
  EXPECT_FALSE(tb.update());
  EXPECT_EQ(tb.front(), 2);
}

TEST(TripleBuffer, ConcurrentProducerNeverTearsAValue) {
  struct Pair {
    long a = 0, b = 0;
  };
  TripleBuffer<Pair> tb;
  std::atomic<bool> done{false};
  std::thread prod([&] {
    for (long i = 1; i <= 200000; ++i) {
      tb.back().a = i;
      tb.back().b = -i;
      tb.publish();
    }
    done = true;
  });
  long last = 0;
  while (!done) {
    if (tb.update()) {
      ASSERT_EQ(tb.front().a, -tb.front().b);
      ASSERT_GE(tb.front().a, last);  // values only move forward
      last = tb.front().a;
    }
  }
  prod.join();
  tb.update();
  EXPECT_EQ(tb.front().a, 200000);
}

TEST(LatencyStats, NearestRankPercentiles) {
  LatencyStats s;
  EXPECT_EQ(s.percentile(50), 0);
  for (int i = 100; i >= 1; --i) s.add(i);
  EXPECT_EQ(s.percentile(50), 50);
  EXPECT_EQ(s.percentile(99), 99);
  EXPECT_EQ(s.percentile(100), 100);
  EXPECT_EQ(s.percentile(0), 1);
}

TEST(LatencyStats, KeepsTheLastWindow) {
  LatencyStats s;
  for (int i = 0; i < LatencyStats::kWindow; ++i) s.add(1000);
  for (int i = 0; i < LatencyStats::kWindow; ++i) s.add(5);
  EXPECT_EQ(s.percentile(100), 5);
}

}  // namespace
}  // namespace pointact::core
