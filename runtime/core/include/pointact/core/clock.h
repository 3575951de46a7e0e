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

/// Stamps from outside the process (DDS samples, camera headers) are used only when plausible: after
/// 1970 and before 2116 (2^62 ns). The difference of two plausible stamps, or of one and now_ns(), then
/// fits in int64; a hostile INT64_MIN stamp would otherwise make `now - stamp` overflow (undefined).
constexpr std::int64_t kMaxPlausibleStampNs = std::int64_t{1} << 62;
constexpr bool plausible_stamp(std::int64_t ns) { return ns > 0 && ns <= kMaxPlausibleStampNs; }

/// now_ns − stamp_ns, saturated to the int64 range: for reports of ages, where a stamp may be one that
/// was refused as implausible (INT64_MIN) and the subtraction must still be defined.
constexpr std::int64_t age_ns(std::int64_t now_ns, std::int64_t stamp_ns) {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(now_ns, stamp_ns, &d)) return stamp_ns < 0 ? INT64_MAX : INT64_MIN;
  return d;
}

/// A ROS 2 / DDS builtin Time as ns since the epoch, or -1 when it is not a time (sec < 0 or
/// nanosec ≥ 10^9, which no clock produces).
constexpr std::int64_t ros_time_ns(std::int32_t sec, std::uint32_t nanosec) {
  if (sec < 0 || nanosec >= 1'000'000'000u) return -1;
  return static_cast<std::int64_t>(sec) * 1'000'000'000 + nanosec;
}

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
