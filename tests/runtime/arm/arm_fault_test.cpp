// The executor's DDS loop under faults, on loopback, in real time: the chunk writer's process is killed
// with SIGKILL mid-stream (the arm must hold within its watchdog and stop time), and the arm's side
// leaving and coming back (the stream is picked up again, the writer sees it go and return). One
// process cannot hold two participants of one domain through dds::Participant, so the second test's
// arm shares the writer's.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include "pointact/arm/arm_loop.h"
#include "pointact/core/clock.h"
#include "pointact/dds/participant.h"

namespace pointact::arm {
namespace {

const double kP0[3] = {0.4, 0.0, 0.3};
constexpr std::int64_t kMs = 1'000'000;

msgs::ActionChunk chunk_at(std::uint64_t seq, std::int64_t stamp_ns) {
  msgs::ActionChunk c{};
  c.seq = seq;
  c.kind = static_cast<std::uint8_t>(msgs::ChunkKind::kMotion);
  c.observation_stamp_ns = stamp_ns;
  c.publish_stamp_ns = stamp_ns;
  c.reference_valid = 1;
  std::memcpy(c.reference_position_m, kP0, sizeof kP0);
  c.horizon = 16;
  c.action_dim = 7;
  c.dt_s = 0.1f;
  for (int k = 0; k < 16; ++k) {
    c.actions[k * 7 + 0] = 0.002f * static_cast<float>(k + 1);
    c.actions[k * 7 + 6] = 0.04f;
  }
  return c;
}

dds::DdsSettings loopback(int domain) {
  dds::DdsSettings s;
  s.domain_id = domain;
  s.profile = "loopback";
  return s;
}

// pointactd's side: motion chunks at 10 Hz with pointactd's QoS (250 ms deadline and lease).
struct ChunkWriter {
  dds::Participant pp;
  dds::Writer<msgs::ActionChunk> wr;
  Status create(int domain) {
    POINTACT_RETURN_IF_ERROR(pp.create(loopback(domain)));
    return wr.create(pp.handle(), dds::LivenessQos{250 * kMs, 250 * kMs});
  }
  void run(const std::atomic<bool>* stop) {
    for (std::uint64_t seq = 1; stop == nullptr || !stop->load(); ++seq) {
      (void)wr.write(chunk_at(seq, core::now_ns()));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
};

// The arm's side: the loop in a thread, its setpoints' states recorded.
struct Arm {
  dds::Participant pp;
  std::unique_ptr<ArmLoop> loop;
  std::atomic<bool> stop{false};
  std::thread thread;
  std::mutex mu;
  ExecState state = ExecState::kNoPose;
  std::uint64_t seq = 0;
  std::int64_t held_since_ns = 0;

  static bool measure(void* ctx, MeasuredPose* out) {
    (void)ctx;
    std::memcpy(out->p_base_m, kP0, sizeof kP0);
    out->gripper_width_m = 0.04;
    return true;
  }
  static void sink(void* ctx, const Setpoint& sp) {
    auto* a = static_cast<Arm*>(ctx);
    std::lock_guard<std::mutex> lock(a->mu);
    if (sp.state == ExecState::kHolding && a->state != ExecState::kHolding) a->held_since_ns = core::monotonic_ns();
    a->state = sp.state;
    if (sp.chunk_seq != 0) a->seq = sp.chunk_seq;
  }
  /// On its own participant (another process's domain), or on `shared` (one domain per process).
  Status start(int domain, const ExecutorConfig& cfg, dds_entity_t shared = 0) {
    if (shared == 0) POINTACT_RETURN_IF_ERROR(pp.create(loopback(domain)));
    POINTACT_RETURN_IF_ERROR(ArmLoop::create(cfg, shared != 0 ? shared : pp.handle(), 30, &loop));
    thread = std::thread([this] {
      ArmLoopIo io;
      io.measure = measure;
      io.sink = sink;
      io.ctx = this;
      loop->run(&stop, io);
    });
    return Status::ok();
  }
  void finish() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  ~Arm() { finish(); }
  bool wait_for(ExecState s, double timeout_s) {
    const std::int64_t end = core::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (core::monotonic_ns() < end) {
      {
        std::lock_guard<std::mutex> lock(mu);
        if (state == s) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
};

TEST(ArmFault, SigkillOfTheChunkWriterHoldsTheArmWithinTheWatchdog) {
  // The writer runs in its own process (forked before this one touches DDS) and is killed with SIGKILL.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ChunkWriter w;
    if (!w.create(82).is_ok()) _exit(3);
    w.run(nullptr);
    _exit(0);
  }
  ExecutorConfig cfg;
  Arm arm;
  ASSERT_TRUE(arm.start(82, cfg).is_ok());
  const bool tracking = arm.wait_for(ExecState::kTracking, 20);
  if (!tracking) kill(pid, SIGKILL), waitpid(pid, nullptr, 0);
  ASSERT_TRUE(tracking) << "no chunk from the writer process";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(arm.wait_for(ExecState::kTracking, 1));
  const std::int64_t killed_ns = core::monotonic_ns();
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  waitpid(pid, nullptr, 0);
  ASSERT_TRUE(arm.wait_for(ExecState::kHolding, 3)) << "the arm never came to a hold";
  std::int64_t held_ns = 0;
  {
    std::lock_guard<std::mutex> lock(arm.mu);
    held_ns = arm.held_since_ns;
  }
  arm.finish();
  // The watchdog (300 ms after the last chunk) plus the stop time bound it; 100 ms for this shared machine.
  const double bound_s = static_cast<double>(cfg.watchdog_ns) / 1e9 + max_stop_time_s(cfg) + 0.1;
  const double took_s = static_cast<double>(held_ns - killed_ns) / 1e9;
  std::printf("SIGKILL -> hold: %.0f ms (bound %.0f ms; liveliness lost seen: %llu)\n", took_s * 1e3, bound_s * 1e3,
              static_cast<unsigned long long>(arm.loop->stats().liveliness_lost));
  EXPECT_LE(took_s, bound_s);
  const ExecutorStats& s = arm.loop->executor().stats();
  EXPECT_GE(s.stops_by[static_cast<int>(ExecEvent::kWatchdog)] + s.stops_by[static_cast<int>(ExecEvent::kSourceLost)],
            1u);
  EXPECT_GT(s.motion_accepted, 3u);
}

TEST(ArmFault, TheArmLeavingAndReturningPicksUpTheStreamAgain) {
  ChunkWriter w;
  ASSERT_TRUE(w.create(83).is_ok());
  std::atomic<bool> stop_writer{false};
  std::thread writer([&] { w.run(&stop_writer); });
  std::uint64_t first_seq = 0;
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE(round);
    {
      Arm arm;
      const Status st = arm.start(83, ExecutorConfig{}, w.pp.handle());
      ASSERT_TRUE(st.is_ok()) << st.message();
      EXPECT_TRUE(arm.wait_for(ExecState::kTracking, 20)) << "the stream was not picked up";
      const std::int64_t end = core::monotonic_ns() + 20'000 * kMs;
      while (w.wr.matched_readers() < 1 && core::monotonic_ns() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      EXPECT_EQ(w.wr.matched_readers(), 1);
      std::lock_guard<std::mutex> lock(arm.mu);
      if (round == 0) {
        first_seq = arm.seq;
      } else {
        EXPECT_GT(arm.seq, first_seq);
      }
    }  // the arm leaves: it stops (decelerating to a hold) and its reader goes
    const std::int64_t end = core::monotonic_ns() + 20'000 * kMs;
    while (w.wr.matched_readers() != 0 && core::monotonic_ns() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_EQ(w.wr.matched_readers(), 0) << "the writer did not see the arm go";
  }
  stop_writer = true;
  writer.join();
}

}  // namespace
}  // namespace pointact::arm
