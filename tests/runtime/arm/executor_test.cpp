// The arm-side executor on a synthetic clock (no DDS, no sleeping): latency compensation, SE(3)
// interpolation, blending, limits, validity, the watchdog, clock jumps, NaN and out-of-order chunks.
#include "pointact/arm/executor.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

namespace pointact::arm {
namespace {

constexpr std::int64_t kWall0 = 1'800'000'000'000'000'000LL, kMono0 = 5'000'000'000LL;
constexpr double kTick = 0.002;  // 500 Hz

TimePoint at(double t_s) {
  const auto ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
  return {kWall0 + ns, kMono0 + ns};
}

const double kP0[3] = {0.4, 0.0, 0.3}, kW0[3] = {0, 0, 0};

/// Steps of `horizon` × dt: step k at (k + 1) · `x_per_step_m` along base x (and `yaw_per_step` about z).
msgs::ActionChunk chunk(std::uint64_t seq, double t_obs_s, int horizon = 10, float dt_s = 0.1f,
                        float x_per_step_m = 0.005f, float yaw_per_step = 0.0f, const double* ref = kP0) {
  msgs::ActionChunk c{};
  c.seq = seq;
  c.kind = static_cast<std::uint8_t>(msgs::ChunkKind::kMotion);
  c.observation_stamp_ns = at(t_obs_s).wall_ns;
  c.reference_valid = 1;
  std::memcpy(c.reference_position_m, ref, sizeof c.reference_position_m);
  c.horizon = static_cast<std::uint16_t>(horizon);
  c.action_dim = 7;
  c.dt_s = dt_s;
  for (int k = 0; k < horizon; ++k) {
    c.actions[k * 7 + 0] = x_per_step_m * static_cast<float>(k + 1);
    c.actions[k * 7 + 5] = yaw_per_step * static_cast<float>(k + 1);
    c.actions[k * 7 + 6] = 0.04f;
  }
  return c;
}

msgs::ActionChunk hold(std::uint64_t seq) {
  msgs::ActionChunk c{};
  c.seq = seq;
  c.kind = static_cast<std::uint8_t>(msgs::ChunkKind::kHold);
  c.action_dim = 7;
  return c;
}

ExecutorConfig unlimited() {
  ExecutorConfig c;
  c.blend = BlendMode::kNone;
  c.max_speed_mps = c.max_rot_speed_radps = 100;
  c.max_accel_mps2 = c.max_rot_accel_radps2 = 1e6;
  return c;
}

Executor make(const ExecutorConfig& c = ExecutorConfig{}) {
  Executor e;
  const Status st = Executor::create(c, &e);
  EXPECT_TRUE(st.is_ok()) << st.message();
  e.set_measured(kP0, kW0, 0.08);
  return e;
}

Setpoint next(Executor* e, double t_s) {
  Setpoint sp;
  EXPECT_TRUE(e->next(at(t_s), &sp));
  return sp;
}

double x(const Setpoint& sp) { return sp.p_base_m[0]; }

TEST(ExecutorConfig, BadValuesAreErrors) {
  EXPECT_TRUE(validate_executor_config(ExecutorConfig{}).is_ok());
  const std::function<void(ExecutorConfig*)> bad[] = {
      [](ExecutorConfig* c) { c->rate_hz = 10; },
      [](ExecutorConfig* c) { c->rate_hz = 2000; },
      [](ExecutorConfig* c) { c->max_accel_mps2 = -1; },
      [](ExecutorConfig* c) { c->max_speed_mps = std::numeric_limits<double>::infinity(); },
      [](ExecutorConfig* c) { c->blend_window_s = 0.5; },  // not below the 300 ms watchdog
      [](ExecutorConfig* c) { c->watchdog_ns = 1'000'000; },
      [](ExecutorConfig* c) { c->envelope.gripper_max_m = -1; },
  };
  for (const auto& make_bad : bad) {
    ExecutorConfig c;
    make_bad(&c);
    Executor e;
    EXPECT_FALSE(Executor::create(c, &e).is_ok());
  }
}

TEST(Executor, NoSetpointAndNoChunkBeforeTheArmsPose) {
  Executor e;
  ASSERT_TRUE(Executor::create(ExecutorConfig{}, &e).is_ok());
  Setpoint sp;
  EXPECT_FALSE(e.next(at(0), &sp));
  EXPECT_EQ(e.on_chunk(chunk(1, 0), at(0)), ExecEvent::kNoMeasuredPose);
  e.set_measured(kP0, kW0, 0.08);
  ASSERT_TRUE(e.next(at(0), &sp));
  EXPECT_EQ(sp.state, ExecState::kHolding);
  EXPECT_DOUBLE_EQ(sp.p_base_m[0], 0.4);
}

TEST(Executor, StepsWhoseTimeHasPassedAreSkipped) {
  // Observed 150 ms before it arrives: the first setpoint is the pose for t_obs + 150 ms (1.5 steps
  // of 5 mm), not step 0.
  Executor e = make(unlimited());
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0), at(0.150)), ExecEvent::kNone);
  EXPECT_NEAR(x(next(&e, 0.150)), 0.4 + 0.0075, 1e-9);
  EXPECT_NEAR(x(next(&e, 0.152)), 0.4 + 0.0076, 1e-9);
  EXPECT_NEAR(x(next(&e, 0.350)), 0.4 + 0.0175, 1e-9);
  EXPECT_EQ(next(&e, 0.352).chunk_seq, 1u);
}

TEST(Executor, PosesAreInterpolatedInSe3) {
  Executor e = make(unlimited());
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0, 10, 0.1f, 0.01f, 0.2f), at(0.0)), ExecEvent::kNone);
  (void)next(&e, 0.0);
  const Setpoint sp = next(&e, 0.05);  // halfway to step 0: 5 mm along x, 0.1 rad about z
  EXPECT_NEAR(x(sp), 0.405, 1e-9);
  const Eigen::Quaterniond q(sp.q_base_xyzw[3], sp.q_base_xyzw[0], sp.q_base_xyzw[1], sp.q_base_xyzw[2]);
  const Eigen::AngleAxisd aa(q);
  EXPECT_NEAR(aa.angle(), 0.1, 1e-9);
  EXPECT_NEAR(std::fabs(aa.axis().z()), 1.0, 1e-9);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

TEST(Executor, NothingRunsPastAChunksValidity) {
  // A slow tick: the next chunk never comes. The chunk says it is valid for 300 ms of its 1 s horizon;
  // after that the executor decelerates and holds, never reaching the later steps.
  ExecutorConfig cfg;
  cfg.watchdog_ns = 2'000'000'000;
  Executor e = make(cfg);
  msgs::ActionChunk c = chunk(1, 0.0, 10, 0.1f, 0.02f);  // 0.2 m/s
  c.valid_until_ns = c.observation_stamp_ns + 300'000'000;
  ASSERT_EQ(e.on_chunk(c, at(0.0)), ExecEvent::kNone);
  double x_at_validity = 0, x_max = 0;
  for (double t = 0; t < 1.5; t += kTick) {
    const Setpoint sp = next(&e, t);
    if (t < 0.3) x_at_validity = x(sp);
    x_max = std::max(x_max, x(sp));
  }
  EXPECT_EQ(e.last_stop(), ExecEvent::kChunkExpired);
  EXPECT_EQ(e.state(), ExecState::kHolding);
  // At most the braking distance v²/2a beyond the pose at the end of validity (0.2²/10 = 4 mm).
  EXPECT_LE(x_max, x_at_validity + 0.2 * 0.2 / (2 * cfg.max_accel_mps2) + 1e-6);
  EXPECT_LT(x_max, 0.4 + 0.1);  // far from the last step (x + 0.2 m)
  // A chunk that arrives after its validity ended is refused.
  msgs::ActionChunk late = chunk(2, 2.0);
  late.valid_until_ns = late.observation_stamp_ns + 100'000'000;
  EXPECT_EQ(e.on_chunk(late, at(2.2)), ExecEvent::kAlreadyExpired);
}

TEST(Executor, TheWatchdogDeceleratesToAHoldWithinTheStopTime) {
  ExecutorConfig cfg;
  Executor e = make(cfg);
  // A stream at 10 Hz for 1 s (each chunk from the pose the arm is at), 0.2 m/s along x.
  Setpoint sp;
  for (int i = 0; i < 500; ++i) {
    const double t = i * kTick;
    if (i % 50 == 0) {
      ASSERT_EQ(e.on_chunk(
                    chunk(static_cast<std::uint64_t>(i / 50 + 1), t, 10, 0.1f, 0.02f, 0.0f, i == 0 ? kP0 : sp.p_base_m),
                    at(t)),
                ExecEvent::kNone);
    }
    sp = next(&e, t);
  }
  ASSERT_EQ(e.state(), ExecState::kTracking);
  const double last_chunk_t = 0.9;
  // The stream stops (pointactd stalled): tracking until the watchdog, then stopping, then holding.
  double stopped_at = -1, held_at = -1;
  Setpoint prev = sp;
  for (int i = 500; i < 1500; ++i) {
    const double t = i * kTick;
    sp = next(&e, t);
    if (stopped_at < 0 && sp.state == ExecState::kStopping) stopped_at = t;
    if (held_at < 0 && sp.state == ExecState::kHolding) held_at = t;
    if (held_at >= 0) {
      EXPECT_DOUBLE_EQ(x(sp), x(prev));  // standing still
    }
    prev = sp;
  }
  EXPECT_EQ(e.last_stop(), ExecEvent::kWatchdog);
  ASSERT_GT(stopped_at, 0);
  ASSERT_GT(held_at, 0);
  EXPECT_NEAR(stopped_at - last_chunk_t, static_cast<double>(cfg.watchdog_ns) / 1e9, 2 * kTick);
  EXPECT_LE(held_at - stopped_at, max_stop_time_s(cfg) + kTick);
  // The writer may have restarted: after a watchdog stop any seq starts a new stream.
  EXPECT_EQ(e.on_chunk(chunk(1, 3.0, 10, 0.1f, 0.005f, 0.0f, prev.p_base_m), at(3.0)), ExecEvent::kNone);
}

TEST(Executor, AHoldOrALostSourceStopsAtOnce) {
  Executor e = make();
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  (void)next(&e, 0.0);
  ASSERT_EQ(e.on_chunk(hold(2), at(0.01)), ExecEvent::kNone);
  EXPECT_EQ(next(&e, 0.012).state == ExecState::kStopping || e.state() == ExecState::kHolding, true);
  EXPECT_EQ(e.last_stop(), ExecEvent::kHoldChunk);
  Executor f = make();
  ASSERT_EQ(f.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  (void)next(&f, 0.0);
  f.on_source_lost(at(0.01));
  EXPECT_NE(f.state(), ExecState::kTracking);
  EXPECT_EQ(f.last_stop(), ExecEvent::kSourceLost);
  EXPECT_EQ(f.on_chunk(chunk(1, 0.02), at(0.02)), ExecEvent::kNone);  // a restarted pointactd counts from 1
}

TEST(Executor, BackwardsAndForwardsClockJumpsNeitherMoveNorReplayAChunk) {
  // Two executors get the same chunk; for one the wall clock jumps back 5 s right after it arrived.
  // Steps are scheduled on the monotonic clock, so both give the same setpoints.
  Executor steady = make(unlimited()), jumped = make(unlimited());
  ASSERT_EQ(steady.on_chunk(chunk(1, 0.0), at(0.01)), ExecEvent::kNone);
  ASSERT_EQ(jumped.on_chunk(chunk(1, 0.0), at(0.01)), ExecEvent::kNone);
  const std::int64_t back = 5'000'000'000;
  for (double t = 0.01; t < 0.5; t += kTick) {
    Setpoint a, b;
    ASSERT_TRUE(steady.next(at(t), &a));
    TimePoint tb = at(t);
    tb.wall_ns -= back;
    ASSERT_TRUE(jumped.next(tb, &b));
    EXPECT_DOUBLE_EQ(x(a), x(b));
  }
  // The producer's clock did not jump: its next chunk looks 5 s in the future and is refused.
  TimePoint now = at(0.5);
  now.wall_ns -= back;
  EXPECT_EQ(jumped.on_chunk(chunk(2, 0.5), now), ExecEvent::kFromTheFuture);
  // A forward jump makes a fresh chunk look older than its horizon: refused, never replayed.
  TimePoint ahead = at(0.5);
  ahead.wall_ns += back;
  EXPECT_EQ(steady.on_chunk(chunk(2, 0.5), ahead), ExecEvent::kAlreadyExpired);
}

TEST(Executor, AChunkWithANanNeverReachesASetpoint) {
  Executor e = make(unlimited());
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  msgs::ActionChunk bad = chunk(2, 0.05);
  bad.actions[3 * 7 + 1] = std::numeric_limits<float>::quiet_NaN();
  char detail[160];
  EXPECT_EQ(e.on_chunk(bad, at(0.05), detail, sizeof detail), ExecEvent::kEnvelope);
  EXPECT_NE(std::strstr(detail, "nan"), nullptr) << detail;
  msgs::ActionChunk no_ref = chunk(3, 0.05);
  no_ref.reference_valid = 0;
  EXPECT_EQ(e.on_chunk(no_ref, at(0.05)), ExecEvent::kMalformed);
  msgs::ActionChunk outside = chunk(4, 0.05, 10, 0.1f, 0.05f);  // ends at x = 0.9 + …
  outside.reference_position_m[0] = 0.86;
  EXPECT_EQ(e.on_chunk(outside, at(0.05)), ExecEvent::kEnvelope);
  for (double t = 0; t < 0.28; t += kTick) {  // within the 300 ms watchdog
    const Setpoint sp = next(&e, t);
    for (double v : sp.p_base_m) ASSERT_TRUE(std::isfinite(v));
    for (double v : sp.q_base_xyzw) ASSERT_TRUE(std::isfinite(v));
    EXPECT_EQ(sp.chunk_seq, 1u);  // still the first chunk
  }
  EXPECT_EQ(e.stats().refused, 3u);
  // Stamps that would overflow the executor's time arithmetic are malformed, not far in the future.
  for (const std::int64_t stamp : {INT64_MAX, INT64_MAX - 1'000'000'000, std::int64_t{-1}, INT64_MIN}) {
    msgs::ActionChunk hostile = chunk(10, 0.05);
    hostile.observation_stamp_ns = stamp;
    EXPECT_EQ(e.on_chunk(hostile, at(0.05)), ExecEvent::kMalformed) << stamp;
    hostile = chunk(11, 0.05);
    hostile.valid_until_ns = stamp;
    if (stamp > 0) {
      EXPECT_EQ(e.on_chunk(hostile, at(0.05)), ExecEvent::kMalformed) << stamp;
    }
  }
}

TEST(Executor, OutOfOrderAndDuplicateChunksLoseToTheNewestSeq) {
  Executor e = make();
  ASSERT_EQ(e.on_chunk(chunk(5, 0.0), at(0.0)), ExecEvent::kNone);
  EXPECT_EQ(e.on_chunk(chunk(5, 0.0), at(0.01)), ExecEvent::kStale);  // duplicate
  EXPECT_EQ(e.on_chunk(chunk(4, 0.0), at(0.01)), ExecEvent::kStale);  // late
  EXPECT_EQ(e.on_chunk(chunk(7, 0.02), at(0.02)), ExecEvent::kNone);
  EXPECT_EQ(e.on_chunk(chunk(6, 0.01), at(0.03)), ExecEvent::kStale);
  EXPECT_EQ(next(&e, 0.03).chunk_seq, 7u);
}

TEST(Executor, SetpointsObeyTheSpeedAndAccelerationLimits) {
  ExecutorConfig cfg;
  cfg.max_speed_mps = 0.2;
  cfg.max_accel_mps2 = 2.0;
  cfg.blend = BlendMode::kNone;
  Executor e = make(cfg);
  // 4.5 cm per 100 ms step (0.45 m/s: inside the chunk envelope, above the executor's 0.2 m/s).
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0, 10, 0.1f, 0.045f), at(0.0)), ExecEvent::kNone);
  std::vector<double> xs;
  for (double t = 0; t < 0.6; t += kTick) xs.push_back(x(next(&e, t)));
  double v_max = 0, a_max = 0;
  for (std::size_t i = 2; i < xs.size(); ++i) {
    const double v = (xs[i] - xs[i - 1]) / kTick, v0 = (xs[i - 1] - xs[i - 2]) / kTick;
    v_max = std::max(v_max, std::fabs(v));
    a_max = std::max(a_max, std::fabs(v - v0) / kTick);
  }
  EXPECT_LE(v_max, 0.2 + 1e-6);
  EXPECT_GT(v_max, 0.19);  // and it does move at the limit
  EXPECT_LE(a_max, 2.0 + 1e-3);
  EXPECT_GT(e.stats().limited_setpoints, 0u);
}

TEST(Executor, AChunkArrivingMidFadeDoesNotMakeTheSetpointJump) {
  ExecutorConfig cfg = unlimited();
  cfg.blend = BlendMode::kCrossfade;
  cfg.blend_window_s = 0.08;
  Executor e = make(cfg);
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  double prev_y = 0, max_step = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = i * kTick;
    // Chunks every 30 ms, each 1 cm further to the side: every fade is interrupted by the next chunk.
    if (i > 0 && i % 15 == 0) {
      const int n = i / 15;  // the n-th chunk after the first
      const double shifted[3] = {kP0[0], kP0[1] + 0.01 * n, kP0[2]};
      ASSERT_EQ(e.on_chunk(chunk(static_cast<std::uint64_t>(n + 1), t, 10, 0.1f, 0.005f, 0.0f, shifted), at(t)),
                ExecEvent::kNone);
    }
    const double y = next(&e, t).p_base_m[1];
    if (i > 0) max_step = std::max(max_step, std::fabs(y - prev_y));
    prev_y = y;
  }
  // Fades that never finish pile the offsets up to about 3 cm, crossed at a smoothstep's steepest
  // 1.5 / 40 per tick: about 1.1 mm per tick. Restarting a fade from the previous chunk's raw pose instead
  // of the blend jumps back by the part already faded, about 3 mm here.
  EXPECT_LT(max_step, 0.002);
}

TEST(Executor, ARestartedWriterIsFollowedAfterAWatchdogPeriodEvenWhileHolding) {
  Executor e = make();
  ASSERT_EQ(e.on_chunk(chunk(40, 0.0), at(0.0)), ExecEvent::kNone);
  ASSERT_EQ(e.on_chunk(hold(41), at(0.05)), ExecEvent::kNone);  // holding now
  for (double t = 0.05; t < 0.2; t += kTick) (void)next(&e, t);
  EXPECT_EQ(e.on_chunk(chunk(1, 0.2), at(0.2)), ExecEvent::kStale);  // within the watchdog: a late sample
  for (double t = 0.2; t < 0.5; t += kTick) (void)next(&e, t);
  EXPECT_EQ(e.on_chunk(chunk(1, 0.5), at(0.5)), ExecEvent::kNone);  // silent for > 300 ms: a new stream
}

TEST(Executor, AnArmOutsideTheBoxOrAFarReferenceGetsNoMotion) {
  Executor e;
  ASSERT_TRUE(Executor::create(ExecutorConfig{}, &e).is_ok());
  const double below_table[3] = {0.4, 0.0, -0.05};
  EXPECT_FALSE(e.set_measured(below_table, kW0, 0.08));
  Setpoint sp;
  EXPECT_FALSE(e.next(at(0), &sp));
  const double inf_w[3] = {0, std::numeric_limits<double>::infinity(), 0};
  EXPECT_FALSE(e.set_measured(kP0, inf_w, 0.08));
  EXPECT_TRUE(e.set_measured(kP0, kW0, 0.08));
  const double far[3] = {0.6, 0.0, 0.3};  // 20 cm from where the arm is
  EXPECT_EQ(e.on_chunk(chunk(1, 0.0, 10, 0.1f, 0.005f, 0.0f, far), at(0.0)), ExecEvent::kReferenceFar);
  EXPECT_EQ(e.on_chunk(chunk(2, 0.0), at(0.0)), ExecEvent::kNone);
}

TEST(Executor, ShutdownStopsAndRefusesEveryLaterChunk) {
  Executor e = make();
  ASSERT_EQ(e.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  (void)next(&e, 0.0);
  e.shutdown();
  EXPECT_EQ(e.last_stop(), ExecEvent::kShutdown);
  EXPECT_EQ(e.on_chunk(chunk(2, 0.01), at(0.01)), ExecEvent::kShutdown);
  for (double t = 0.002; t < 0.5; t += kTick) (void)next(&e, t);
  EXPECT_EQ(e.state(), ExecState::kHolding);
}

// Peak acceleration of the setpoints over the first 100 ms after a second chunk replaces the first: the
// second one's trajectory is 1 cm to the side (what a new chunk from a new observation looks like).
double boundary_peak_accel(BlendMode mode) {
  ExecutorConfig cfg = unlimited();
  cfg.blend = mode;
  Executor e = make(cfg);
  EXPECT_EQ(e.on_chunk(chunk(1, 0.0), at(0.0)), ExecEvent::kNone);
  std::vector<double> ys;
  double peak = 0;
  for (double t = 0; t < 0.4; t += kTick) {
    if (std::fabs(t - 0.2) < kTick / 2) {
      const double shifted[3] = {kP0[0], kP0[1] + 0.01, kP0[2]};
      EXPECT_EQ(e.on_chunk(chunk(2, 0.2, 10, 0.1f, 0.005f, 0.0f, shifted), at(t)), ExecEvent::kNone);
    }
    ys.push_back(next(&e, t).p_base_m[1]);
    const std::size_t n = ys.size();
    if (n >= 3 && t >= 0.2 && t < 0.3) {
      peak = std::max(peak, std::fabs(ys[n - 1] - 2 * ys[n - 2] + ys[n - 3]) / (kTick * kTick));
    }
  }
  return peak;
}

TEST(Executor, CrossfadingLowersThePeakAccelerationAtAChunkBoundary) {
  const double none = boundary_peak_accel(BlendMode::kNone);
  const double fade = boundary_peak_accel(BlendMode::kCrossfade);
  // Without blending the 1 cm step is taken in one tick (≈ 0.01 / 0.002² = 2500 m/s²).
  EXPECT_GT(none, 1000.0);
  EXPECT_LT(fade, none / 10);
}

}  // namespace
}  // namespace pointact::arm
