#include "pointact/core/clock.h"

#include <cerrno>
#include <ctime>

namespace pointact::core {

namespace {
std::int64_t read(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

std::int64_t now_ns() { return read(CLOCK_REALTIME); }
std::int64_t monotonic_ns() { return read(CLOCK_MONOTONIC); }

Clock system_clock() {
  Clock c;
  c.now_fn = [](void*) { return now_ns(); };
  c.monotonic_fn = [](void*) { return monotonic_ns(); };
  return c;
}

void sleep_until_monotonic(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

}  // namespace pointact::core
