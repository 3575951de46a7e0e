#include "rate_pacer.h"

#include <algorithm>

#include "pointact/core/clock.h"

namespace pointact::node {

namespace {
constexpr std::int64_t kStopPollNs = 20'000'000;  // how promptly a stop request ends a wait
}

RatePacer::RatePacer(double rate_hz, bool fixed_rate)
    : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)), fixed_(fixed_rate), next_ns_(core::monotonic_ns()) {}

void RatePacer::wait_next(bool moved, const std::atomic<bool>* stop) {
  if (!fixed_ && moved) {
    next_ns_ = core::monotonic_ns();
    return;
  }
  next_ns_ += period_ns_;
  const std::int64_t now = core::monotonic_ns();
  if (next_ns_ < now) next_ns_ = now;
  while (!stop->load(std::memory_order_acquire) && core::monotonic_ns() < next_ns_) {
    core::sleep_until_monotonic(std::min(next_ns_, core::monotonic_ns() + kStopPollNs));
  }
}

}  // namespace pointact::node
