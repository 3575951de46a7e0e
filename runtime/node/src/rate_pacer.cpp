#include "rate_pacer.h"

#include <algorithm>

#include "pointact/core/clock.h"

namespace pointact::node {

namespace {
constexpr std::int64_t kStopPollNs = 20'000'000;  // how promptly a stop request ends a wait
}

RatePacer::RatePacer(double rate_hz, bool fixed_rate)
    : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)), fixed_(fixed_rate), next_ns_(core::monotonic_ns()) {}

std::int64_t RatePacer::next_due_ns(bool moved, std::int64_t now_ns) {
  if (!fixed_ && moved) {
    next_ns_ = now_ns + kMinTickGapNs;
    return next_ns_;
  }
  next_ns_ += period_ns_;
  next_ns_ = std::max(next_ns_, now_ns + kMinTickGapNs);  // late: no catching up in a burst
  return next_ns_;
}

void RatePacer::wait_next(bool moved, const std::atomic<bool>* stop) {
  const std::int64_t due = next_due_ns(moved, core::monotonic_ns());
  while (!stop->load(std::memory_order_acquire) && core::monotonic_ns() < due) {
    core::sleep_until_monotonic(std::min(due, core::monotonic_ns() + kStopPollNs));
  }
}

}  // namespace pointact::node
