#include "sd_notify.h"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace pointact::firmware {

Status open_notify_socket(const char* path, NotifySocket* out) {
  *out = NotifySocket{};
  if (path == nullptr || path[0] == '\0') return Status::ok();
  const std::size_t n = std::strlen(path);
  if (n >= sizeof(out->addr.sun_path)) {
    return Status::error(StatusCode::kInvalidArgument, "NOTIFY_SOCKET '%s' is longer than a socket path", path);
  }
  if (path[0] != '/' && path[0] != '@') {
    return Status::error(StatusCode::kInvalidArgument, "NOTIFY_SOCKET '%s' is neither a path nor @abstract", path);
  }
  out->addr.sun_family = AF_UNIX;
  std::memcpy(out->addr.sun_path, path, n);
  if (path[0] == '@') out->addr.sun_path[0] = '\0';  // abstract namespace: the name is not NUL-terminated
  out->addr_len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n + (path[0] == '@' ? 0 : 1));
  out->fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (out->fd < 0) {
    return Status::error(StatusCode::kUnavailable, "NOTIFY_SOCKET: socket(): %s", std::strerror(errno));
  }
  return Status::ok();
}

void close_notify_socket(NotifySocket* s) {
  if (s->fd >= 0) ::close(s->fd);
  *s = NotifySocket{};
}

bool notify(const NotifySocket& s, const char* message) {
  if (s.fd < 0) return false;
  const ssize_t sent = ::sendto(s.fd, message, std::strlen(message), MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&s.addr), s.addr_len);
  return sent == static_cast<ssize_t>(std::strlen(message));
}

std::int64_t watchdog_ping_period_ns(const char* watchdog_usec, const char* watchdog_pid, long pid) {
  if (watchdog_usec == nullptr || watchdog_usec[0] == '\0') return 0;
  char* end = nullptr;
  errno = 0;
  const unsigned long long usec = std::strtoull(watchdog_usec, &end, 10);
  if (errno != 0 || *end != '\0' || usec == 0 || usec > 3600ull * 1000000ull) return 0;
  if (watchdog_pid != nullptr && watchdog_pid[0] != '\0') {
    errno = 0;
    const long owner = std::strtol(watchdog_pid, &end, 10);
    if (errno != 0 || *end != '\0' || owner != pid) return 0;
  }
  return static_cast<std::int64_t>(usec) * 1000 / 2;
}

void run_progress_watchdog(const NotifySocket& s, const std::atomic<std::uint64_t>& progress,
                           std::int64_t ping_period_ns, const std::atomic<bool>& stop, ProgressWatchdogStats* stats) {
  using clock = std::chrono::steady_clock;
  constexpr auto kPoll = std::chrono::milliseconds(5);
  const std::uint64_t at_start = progress.load();
  while (!stop.load() && progress.load() == at_start) std::this_thread::sleep_for(kPoll);
  if (stop.load()) return;
  stats->ready_sent = notify(s, "READY=1\nSTATUS=control loop running");
  std::uint64_t last = progress.load();
  auto next = clock::now();
  const auto period = std::chrono::nanoseconds(ping_period_ns > 0 ? ping_period_ns : 1'000'000'000);
  while (!stop.load()) {
    next += period;
    while (!stop.load() && clock::now() < next) std::this_thread::sleep_for(kPoll);
    if (stop.load()) break;
    const std::uint64_t now = progress.load();
    if (ping_period_ns <= 0) continue;
    if (now != last) {
      notify(s, "WATCHDOG=1");
      ++stats->pings;
    } else {
      // No progress for a whole period: withhold the ping so that systemd restarts a stalled loop.
      char msg[96];
      std::snprintf(msg, sizeof msg, "STATUS=control loop stalled at tick %llu", static_cast<unsigned long long>(now));
      notify(s, msg);
      ++stats->missed;
    }
    last = now;
  }
  notify(s, "STOPPING=1");
}

}  // namespace pointact::firmware
