// systemd's notify protocol as pointactd speaks it: messages reach a datagram socket, READY=1 waits for
// the first tick, WATCHDOG=1 stops when the progress counter stops (a stalled loop is restarted), and
// the health gate's reason filter.
#include "sd_notify.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "health_gate.h"

namespace pointact::firmware {
namespace {

// A bound datagram socket standing in for systemd's.
struct FakeSystemd {
  int fd = -1;
  std::string path;
  FakeSystemd() {
    path = "/tmp/pointact_notify_" + std::to_string(getpid()) + "_" + std::to_string(reinterpret_cast<uintptr_t>(this));
    ::unlink(path.c_str());
    fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    timeval tv{0, 2000};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~FakeSystemd() {
    ::close(fd);
    ::unlink(path.c_str());
  }
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    char buf[512];
    for (;;) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
};

int count_prefix(const std::vector<std::string>& msgs, const std::string& prefix) {
  int n = 0;
  for (const auto& m : msgs) n += m.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

TEST(SdNotify, NoSocketIsNotAnErrorAndSendsNothing) {
  NotifySocket s;
  ASSERT_TRUE(open_notify_socket(nullptr, &s).is_ok());
  EXPECT_EQ(s.fd, -1);
  EXPECT_FALSE(notify(s, "READY=1"));
}

TEST(SdNotify, RefusesARelativeOrOverlongPath) {
  NotifySocket s;
  EXPECT_FALSE(open_notify_socket("run/notify", &s).is_ok());
  EXPECT_FALSE(open_notify_socket(("/" + std::string(200, 'x')).c_str(), &s).is_ok());
}

TEST(SdNotify, AMessageReachesTheSocket) {
  FakeSystemd sd;
  NotifySocket s;
  ASSERT_TRUE(open_notify_socket(sd.path.c_str(), &s).is_ok());
  EXPECT_TRUE(notify(s, "STATUS=hello"));
  const auto got = sd.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], "STATUS=hello");
  close_notify_socket(&s);
}

TEST(SdNotify, AnAbstractSocketNameIsSentWithoutItsAt) {
  const std::string name = "pointact_notify_test_" + std::to_string(getpid());
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path + 1, name.data(), name.size());  // sun_path[0] = 0: the abstract namespace
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a),
                   static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size())),
            0);
  timeval tv{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  NotifySocket s;
  ASSERT_TRUE(open_notify_socket(("@" + name).c_str(), &s).is_ok());
  EXPECT_TRUE(notify(s, "READY=1"));
  char buf[64];
  const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  EXPECT_EQ(std::string(buf, n > 0 ? static_cast<std::size_t>(n) : 0), "READY=1");
  close_notify_socket(&s);
  ::close(fd);
}

TEST(SdNotify, WatchdogPeriodIsHalfOfWatchdogUsecForThisProcessOnly) {
  EXPECT_EQ(watchdog_ping_period_ns("2000000", nullptr, 42), 1'000'000'000);
  EXPECT_EQ(watchdog_ping_period_ns("2000000", "42", 42), 1'000'000'000);
  EXPECT_EQ(watchdog_ping_period_ns("2000000", "41", 42), 0);
  EXPECT_EQ(watchdog_ping_period_ns(nullptr, nullptr, 42), 0);
  EXPECT_EQ(watchdog_ping_period_ns("0", nullptr, 42), 0);
  EXPECT_EQ(watchdog_ping_period_ns("12abc", nullptr, 42), 0);
  EXPECT_EQ(watchdog_ping_period_ns("-5", nullptr, 42), 0);
}

TEST(SdNotify, ReadyWaitsForProgressAndPingsStopWhenProgressStops) {
  FakeSystemd sd;
  NotifySocket s;
  ASSERT_TRUE(open_notify_socket(sd.path.c_str(), &s).is_ok());
  std::atomic<std::uint64_t> ticks{0};
  std::atomic<bool> stop{false};
  ProgressWatchdogStats stats;
  std::thread t([&] { run_progress_watchdog(s, ticks, 50'000'000, stop, &stats); });

  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  auto got = sd.drain();
  EXPECT_TRUE(got.empty()) << "READY=1 before the loop ticked: " << got[0];

  // The loop ticks: READY, then pings.
  std::atomic<bool> ticking{true};
  std::thread loop([&] {
    while (ticking.load()) {
      ticks.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  got = sd.drain();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got[0].rfind("READY=1", 0), 0u) << got[0];
  EXPECT_GE(count_prefix(got, "WATCHDOG=1"), 3);

  // The loop stalls: no more pings, a STATUS saying so.
  ticking.store(false);
  loop.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  (void)sd.drain();  // at most one ping for the period in which the loop stopped
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  got = sd.drain();
  EXPECT_EQ(count_prefix(got, "WATCHDOG=1"), 0);
  EXPECT_GE(count_prefix(got, "STATUS=control loop stalled"), 3);

  stop.store(true);
  t.join();
  got = sd.drain();
  EXPECT_EQ(count_prefix(got, "STOPPING=1"), 1);
  EXPECT_TRUE(stats.ready_sent);
  EXPECT_GE(stats.missed, 3u);
  close_notify_socket(&s);
}

TEST(HealthGate, ReasonListParsesKnownNamesAndRefusesUnknownOnes) {
  std::uint32_t mask = 99;
  ASSERT_TRUE(parse_reason_list("none", &mask).is_ok());
  EXPECT_EQ(mask, 0u);
  ASSERT_TRUE(parse_reason_list("instruction_missing,grounding_missing", &mask).is_ok());
  EXPECT_EQ(mask, (1u << 6) | (1u << 7));
  const Status bad = parse_reason_list("instruction_missing,grounding_misssing", &mask);
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(std::string(bad.message()).find("grounding_misssing"), std::string::npos);
}

TEST(HealthGate, OkPassesFaultNeverAndHoldOnlyWithAllowedReasons) {
  const std::uint32_t idle = (1u << 6) | (1u << 7);
  EXPECT_TRUE(health_acceptable(0, 0, 0));
  EXPECT_TRUE(health_acceptable(2, 1u << 6, idle));
  EXPECT_FALSE(health_acceptable(2, (1u << 6) | 1u, idle));  // state_missing is not idle
  EXPECT_FALSE(health_acceptable(3, 1u << 15, ~0u));         // a fault is never healthy
  EXPECT_FALSE(health_acceptable(2, 1u << 6, 0));
}

}  // namespace
}  // namespace pointact::firmware
