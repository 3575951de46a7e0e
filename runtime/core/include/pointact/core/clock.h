// The one clock every stamp in pointact uses: CLOCK_REALTIME in nanoseconds, the clock Cyclone stamps
// samples with (dds_time) and ROS 2 uses for header stamps, so ages compare across processes on one host
// (and across hosts with PTP/NTP). Durations inside the process use the monotonic clock.
#pragma once

#include <cstdint>

namespace pointact::core {

std::int64_t now_ns();        ///< CLOCK_REALTIME, ns since the Unix epoch
std::int64_t monotonic_ns();  ///< CLOCK_MONOTONIC, ns
/// Sleeps until the monotonic time `deadline_ns` (returns early only on a signal).
void sleep_until_monotonic(std::int64_t deadline_ns);

/// A clock handed to code that judges ages or times stages (the pipeline), so that tests can drive it
/// with a fake one instead of sleeping. Plain function pointers: calling it allocates nothing.
struct Clock {
  std::int64_t (*now_fn)(void* ctx) = nullptr;        ///< like now_ns()
  std::int64_t (*monotonic_fn)(void* ctx) = nullptr;  ///< like monotonic_ns()
  void* ctx = nullptr;
  std::int64_t now() const { return now_fn(ctx); }
  std::int64_t monotonic() const { return monotonic_fn(ctx); }
};

/// now_ns() and monotonic_ns() behind the Clock interface.
Clock system_clock();

}  // namespace pointact::core
