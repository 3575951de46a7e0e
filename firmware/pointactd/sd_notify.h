// systemd's service notification protocol spoken directly (a datagram on $NOTIFY_SOCKET), so that
// pointactd can be a Type=notify service with a watchdog without linking libsystemd. The watchdog
// pings only while the control loop makes progress: a stalled loop is restarted, not just a dead one.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <atomic>
#include <cstdint>

#include "pointact/core/status.h"

namespace pointact::firmware {

struct NotifySocket {
  int fd = -1;
  sockaddr_un addr{};
  socklen_t addr_len = 0;
};

/// Opens a datagram socket towards `path` ($NOTIFY_SOCKET: a file path, or "@name" for an abstract
/// socket). Not running under systemd is not an error: an empty or null path leaves *out closed.
Status open_notify_socket(const char* path, NotifySocket* out);
void close_notify_socket(NotifySocket* s);
/// Sends one message ("READY=1", "WATCHDOG=1", "STATUS=…"); false if closed or the send failed.
bool notify(const NotifySocket& s, const char* message);

/// The ping period systemd asks for: half of $WATCHDOG_USEC, 0 when there is no watchdog (unset, 0,
/// malformed, or $WATCHDOG_PID naming another process). `pid` is this process's id.
std::int64_t watchdog_ping_period_ns(const char* watchdog_usec, const char* watchdog_pid, long pid);

struct ProgressWatchdogStats {
  std::uint64_t pings = 0;   ///< WATCHDOG=1 sent
  std::uint64_t missed = 0;  ///< periods without progress (no ping sent)
  bool ready_sent = false;
};

/// Runs until *stop: sends READY=1 once `progress` has advanced (the control loop ticked), then, every
/// `ping_period_ns` (0: no watchdog), WATCHDOG=1 only if `progress` advanced since the last period, and
/// STOPPING=1 when stopping. Allocates nothing.
void run_progress_watchdog(const NotifySocket& s, const std::atomic<std::uint64_t>& progress,
                           std::int64_t ping_period_ns, const std::atomic<bool>& stop, ProgressWatchdogStats* stats);

}  // namespace pointact::firmware
