// Pipeline::tick, the safety core, without DDS and without sleeping: a fake clock, the small fixture
// converted to an int8 device model, a 64 × 48 camera over a flat table 0.8 m away (zero depth for
// u < 12). Every bad-input class yields no motion, a hold and its own reason; sub-goals switch and
// latch; a new episode forgets the held targets; a grounding is lifted with the depth frame nearest
// its stamp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/kernels/isa.h"
#include "pointact/pipeline/pipeline.h"
#include "pointact/vlm/reply_format.h"
#include "test_world.h"

namespace pointact::pipeline {
namespace {

using testing::kH;
using testing::kHoleCols;
using testing::kTableMm;
using testing::kVlTokens;
using testing::kVlWidth;
using testing::kW;
using testing::test_calibration;
constexpr std::int64_t kT0 = 1'800'000'000'000'000'000LL;  // the fake wall clock starts here
constexpr std::int64_t kMs = 1'000'000;

struct FakeClock {
  std::int64_t now_ns = kT0;
  std::int64_t mono_ns = 1'000;
  core::Clock clock() {
    core::Clock c;
    c.ctx = this;
    c.now_fn = [](void* p) { return static_cast<FakeClock*>(p)->now_ns; };
    // Each read advances 1 µs: stage timings are positive and ordered without real time.
    c.monotonic_fn = [](void* p) { return static_cast<FakeClock*>(p)->mono_ns += 1'000; };
    return c;
  }
};

std::string model_path() {
  const char* m = std::getenv("POINTACT_SMALL_MODEL");
  return m != nullptr ? m : "";
}

// The fixture's head has random weights: its steps jump by up to 69 mm (the statistics' ±0.02 m per
// axis, from one extreme to the other). The other tests need motion, so they widen the step limits;
// the envelope tests below set their own.
void widen_for_random_head(safety::Envelope* e) {
  e->max_step_translation_m = 0.1;
  e->max_speed_mps = 1.0;
  e->max_step_rotation_rad = 0.5;
  e->max_rot_speed_radps = 5.0;
}

// One pipeline with its inputs; tests mutate the inputs and tick.
struct World {
  FakeClock fake;
  kernels::ThreadPool pool{1};
  std::unique_ptr<Pipeline> pipe;
  sensors::DepthHistory depth{8, kW, kH};
  RobotState state;
  Instruction instruction;
  std::unique_ptr<Grounding> grounding = std::make_unique<Grounding>();
  VlFeaturesFrame features;
  std::unique_ptr<TickReport> report = std::make_unique<TickReport>();
  std::int64_t frame_stamp_ns = 0;
  bool with_state = true, with_instruction = true, with_features = true, with_depth = true;

  explicit World(const std::function<void(PipelineConfig*)>& tweak = {},
                 models::Precision precision = models::Precision::kInt8, const std::string& path = model_path()) {
    PipelineConfig cfg;
    widen_for_random_head(&cfg.envelope);
    if (tweak) tweak(&cfg);
    models::DeviceModel model;
    Status st = models::open_device_model(path, &model);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!st.is_ok()) return;
    std::unique_ptr<models::Gr00tHead> head;
    st = models::Gr00tHead::load(model, kernels::detect_isa_support().best(), 32, 1, precision, &head);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!st.is_ok()) return;
    st = Pipeline::create(cfg, test_calibration(), std::move(head), model.info.normalization, &pool, fake.clock(),
                          &pipe);
    EXPECT_TRUE(st.is_ok()) << st.message();
    frame_stamp_ns = add_frame(kTableMm, kT0 - 30 * kMs);
    state.stamp_ns = kT0 - 5 * kMs;
    state.tcp_position_m[0] = 0.4;
    state.tcp_position_m[2] = 0.3;
    state.finger_width_m[0] = state.finger_width_m[1] = 0.04;  // open
    instruction.episode_id = 1;
    reserve_vl_frame(32, kVlWidth, &features);
    features.valid = true;
    features.stamp_ns = kT0 - 50 * kMs;
    features.episode_id = 1;
    features.sample_id = 1;
    features.num_tokens = kVlTokens;
    features.width = kVlWidth;
    for (int i = 0; i < kVlTokens * kVlWidth; ++i)
      features.data[static_cast<std::size_t>(i)] = 0.1f * std::sin(0.37f * i);
    for (int i = 0; i < kVlTokens; ++i) features.image_mask[i] = i < 6, features.attention_mask[i] = 1;
    set_points(600, 500, 800, 700);
  }
  /// A flat frame at `table_mm` (with the zero-depth hole), stamped `stamp_ns`.
  std::int64_t add_frame(std::uint16_t table_mm, std::int64_t stamp_ns) {
    std::uint16_t* d = depth.begin_write();
    for (int v = 0; v < kH; ++v) {
      for (int u = 0; u < kW; ++u) d[v * kW + u] = u < kHoleCols ? 0 : table_mm;
    }
    depth.end_write(stamp_ns);
    return stamp_ns;
  }
  /// A grounding of two points in normalised [0, 1000] coordinates for the current frame.
  void set_points(double tx, double ty, double px, double py) {
    *grounding = Grounding{};
    grounding->source_stamp_ns = frame_stamp_ns;
    grounding->episode_id = instruction.episode_id;
    grounding->image_width = kW;
    grounding->image_height = kH;
    grounding->coord_mode = static_cast<std::uint8_t>(CoordMode::kNormalized1000);
    grounding->num_points = 2;
    grounding->points[0] = {tx, ty, static_cast<std::uint8_t>(PointRole::kTarget)};
    grounding->points[1] = {px, py, static_cast<std::uint8_t>(PointRole::kPlacement)};
  }
  void set_reply(const char* text) {
    *grounding = Grounding{};
    grounding->source_stamp_ns = frame_stamp_ns;
    grounding->episode_id = instruction.episode_id;
    grounding->reply_length = static_cast<std::uint32_t>(std::strlen(text));
    std::memcpy(grounding->reply, text, grounding->reply_length);
  }
  /// One tick; `send_grounding`: the grounding arrives on this tick.
  const TickReport& tick(bool send_grounding = false) {
    TickInputs in;
    in.state = with_state ? &state : nullptr;
    in.instruction = with_instruction ? &instruction : nullptr;
    in.new_grounding = send_grounding ? grounding.get() : nullptr;
    in.features = with_features ? &features : nullptr;
    in.depth = with_depth ? &depth : nullptr;
    pipe->tick(in, report.get());
    return *report;
  }
  /// Ticks with a good grounding until moving (one tick).
  void start_moving() {
    const TickReport& r = tick(true);
    ASSERT_TRUE(r.motion) << r.detail;
  }
};

bool model_available() {
  if (model_path().empty()) {
    ADD_FAILURE() << "POINTACT_SMALL_MODEL is not set (ctest sets it to the generated device model)";
    return false;
  }
  return true;
}

void expect_hold(const TickReport& r, Reason reason, const std::string& name) {
  EXPECT_FALSE(r.motion) << name;
  EXPECT_EQ(r.chunk.kind, ChunkKind::kHold) << name;
  EXPECT_EQ(r.chunk.horizon, 0) << name;
  EXPECT_TRUE(has(r.blocking, reason)) << name << ": blocking " << r.blocking << ", detail: " << r.detail;
  EXPECT_TRUE(has(r.reasons, reason)) << name;
  EXPECT_NE(r.detail[0], '\0') << name;
  EXPECT_NE(r.health, HealthState::kOk) << name;
  for (double d : r.chunk.displacement_m) EXPECT_EQ(d, 0.0) << name;
  for (float a : r.chunk.actions) {
    if (a != 0.0f) {
      ADD_FAILURE() << name << ": a hold carries actions";
      break;
    }
  }
}

TEST(PipelineTick, GoodInputsMoveTowardsTheLiftedTarget) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  const TickReport& r = w.tick(true);
  ASSERT_TRUE(r.motion) << r.detail;
  EXPECT_TRUE(r.publish);
  EXPECT_TRUE(r.grounding_received);
  EXPECT_TRUE(r.grounding_accepted);
  EXPECT_EQ(r.blocking, 0u);
  EXPECT_EQ(r.health, HealthState::kOk);
  EXPECT_EQ(r.chunk.kind, ChunkKind::kMotion);
  EXPECT_EQ(r.chunk.episode_id, 1u);
  EXPECT_EQ(r.chunk.horizon, 6);
  EXPECT_EQ(r.chunk.action_dim, 7);
  EXPECT_EQ(r.chunk.observation_stamp_ns, w.state.stamp_ns);
  EXPECT_EQ(r.chunk.reference_position_m[0], 0.4);
  EXPECT_EQ(r.chunk.reference_position_m[2], 0.3);
  // Normalised (600, 500) of a table 0.8 m along base +x, camera 0.5 m up: x = 0.8, z = 0.5.
  EXPECT_NEAR(r.chunk.target_point_m[0], 0.8, 1e-3);
  EXPECT_NEAR(r.chunk.target_point_m[2], 0.5, 0.02);
  EXPECT_TRUE(r.has_targets);
  EXPECT_EQ(r.target_point_m[0], r.chunk.target_point_m[0]);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.chunk.displacement_m[i], r.chunk.target_point_m[i] - w.state.tcp_position_m[i]);
  }
  // Within the statistics: ±0.02 m, ±0.1 rad, gripper [0, 0.08] m.
  const double lo[7] = {-0.02, -0.02, -0.02, -0.1, -0.1, -0.1, 0.0}, hi[7] = {0.02, 0.02, 0.02, 0.1, 0.1, 0.1, 0.08};
  for (int i = 0; i < r.chunk.horizon * r.chunk.action_dim; ++i) {
    ASSERT_TRUE(std::isfinite(r.chunk.actions[i]));
    EXPECT_GE(r.chunk.actions[i], lo[i % 7] - 1e-6);
    EXPECT_LE(r.chunk.actions[i], hi[i % 7] + 1e-6);
  }
  EXPECT_TRUE(r.chunk.reference_valid);
  EXPECT_NEAR(static_cast<double>(r.chunk.valid_until_ns - r.chunk.observation_stamp_ns), 6 * 100 * kMs,
              1e3);  // 6 x 0.1 s
  // Ages come from the injected clock.
  EXPECT_EQ(r.state_age_ns, 5 * kMs);
  EXPECT_EQ(r.features_age_ns, 50 * kMs);
  EXPECT_EQ(r.depth_age_ns, 30 * kMs);
  EXPECT_EQ(r.grounding_age_ns, 30 * kMs);
  EXPECT_GT(r.timing.head_ns, 0);
  EXPECT_GE(r.timing.total_ns, r.timing.head_ns);
  // The held target drives later ticks without a new grounding; seq increases.
  const std::uint64_t seq = r.chunk.seq;
  const TickReport& r2 = w.tick();
  EXPECT_TRUE(r2.motion) << r2.detail;
  EXPECT_EQ(r2.chunk.seq, seq + 1);
  EXPECT_FALSE(r2.grounding_received);
}

TEST(PipelineTick, EveryBadInputClassYieldsAHoldAndItsReason) {
  if (!model_available()) return;
  struct Case {
    const char* name;
    Reason reason;
    std::function<void(World&)> make_bad;
    bool send_grounding;
  };
  const std::vector<Case> cases = {
      {"no robot state", Reason::kStateMissing, [](World& w) { w.with_state = false; }, false},
      {"stale robot state", Reason::kStateStale, [](World& w) { w.state.stamp_ns = kT0 - 101 * kMs; }, false},
      {"robot state from the future", Reason::kStateStale, [](World& w) { w.state.stamp_ns = kT0 + 101 * kMs; }, false},
      {"NaN TCP position", Reason::kStateInvalid, [](World& w) { w.state.tcp_position_m[1] = std::nan(""); }, false},
      {"infinite rotation", Reason::kStateInvalid, [](World& w) { w.state.tcp_rotvec_rad[2] = INFINITY; }, false},
      {"NaN finger width", Reason::kStateInvalid, [](World& w) { w.state.finger_width_m[0] = std::nan(""); }, false},
      {"emergency stop", Reason::kRobotFault, [](World& w) { w.state.estop = true; }, false},
      {"arm fault", Reason::kRobotFault, [](World& w) { w.state.fault = true; }, false},
      {"no VL features", Reason::kFeaturesMissing, [](World& w) { w.with_features = false; }, false},
      {"invalid VL features", Reason::kFeaturesInvalid,
       [](World& w) {
         w.features.valid = false;
         std::snprintf(w.features.problem, sizeof w.features.problem, "vl_features token 3 is not finite");
       },
       false},
      {"stale VL features", Reason::kFeaturesStale, [](World& w) { w.features.stamp_ns = kT0 - 1001 * kMs; }, false},
      {"VL features from the future", Reason::kFeaturesStale, [](World& w) { w.features.stamp_ns = kT0 + 1001 * kMs; },
       false},
      {"VL features of another episode", Reason::kFeaturesOtherEpisode, [](World& w) { w.features.episode_id = 9; },
       false},
      {"no instruction", Reason::kInstructionMissing, [](World& w) { w.with_instruction = false; }, false},
      {"grounding for another episode", Reason::kGroundingOtherEpisode, [](World& w) { w.grounding->episode_id = 7; },
       true},
      {"grounding with one point", Reason::kGroundingMalformed, [](World& w) { w.grounding->num_points = 1; }, true},
      {"grounding with an unknown coordinate mode", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->coord_mode = 2; }, true},
      {"grounding with two targets", Reason::kGroundingMalformed, [](World& w) { w.grounding->points[1].role = 0; },
       true},
      {"grounding with an unknown role", Reason::kGroundingMalformed, [](World& w) { w.grounding->points[1].role = 5; },
       true},
      {"grounding without a source stamp", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->source_stamp_ns = 0; }, true},
      {"grounding for another image size", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->image_width = 640; }, true},
      {"grounding with a NaN point", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->points[0].u = std::nan(""); }, true},
      {"grounding with neither points nor reply", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->num_points = 0; }, true},
      {"malformed VLM reply (truncated JSON)", Reason::kGroundingMalformed,
       [](World& w) { w.set_reply("[{\"point_2d\": [600, 500], \"role\": \"target\"},"); }, true},
      {"VLM reply claiming more bytes than it holds", Reason::kGroundingMalformed,
       [](World& w) {
         w.set_reply("[{\"point_2d\": [600, 500], \"role\": \"target\"}");
         w.grounding->reply_length = 1'000'000;
       },
       true},
      {"point outside the normalised range", Reason::kGroundingOutsideImage,
       [](World& w) { w.set_points(1200, 500, 800, 700); }, true},
      {"pixel outside the image", Reason::kGroundingOutsideImage,
       [](World& w) {
         w.set_points(70, 20, 40, 30);
         w.grounding->coord_mode = static_cast<std::uint8_t>(CoordMode::kPixels);
       },
       true},
      {"point on zero depth", Reason::kGroundingNoDepth, [](World& w) { w.set_points(50, 500, 800, 700); }, true},
      {"placement on zero depth", Reason::kGroundingNoDepth, [](World& w) { w.set_points(600, 500, 50, 700); }, true},
      {"grounding for an image not in the depth history", Reason::kGroundingNoFrame,
       [](World& w) { w.grounding->source_stamp_ns -= 500 * kMs; }, true},
      {"grounding of an image from before the episode began", Reason::kGroundingStale,
       [](World& w) { w.grounding->source_stamp_ns -= 10'000 * kMs; }, true},
      {"no camera configured", Reason::kGroundingNoFrame, [](World& w) { w.with_depth = false; }, true},
      // Hostile values found in review: stamps that overflow `now - stamp`, a finite but impossible state,
      // a pixel coordinate that overflows int, and the E-stop flag on an otherwise unusable state.
      {"robot state stamped INT64_MIN", Reason::kStateInvalid, [](World& w) { w.state.stamp_ns = INT64_MIN; }, false},
      {"robot state stamped INT64_MAX", Reason::kStateInvalid, [](World& w) { w.state.stamp_ns = INT64_MAX; }, false},
      {"robot state TCP 3 m away", Reason::kStateInvalid, [](World& w) { w.state.tcp_position_m[0] = 3.4; }, false},
      {"robot state below the table", Reason::kStateInvalid, [](World& w) { w.state.tcp_position_m[2] = -1.0; }, false},
      {"robot state finger 0.5 m wide", Reason::kStateInvalid, [](World& w) { w.state.finger_width_m[1] = 0.5; },
       false},
      {"emergency stop with a NaN pose", Reason::kRobotFault,
       [](World& w) {
         w.state.estop = true;
         w.state.tcp_position_m[0] = std::nan("");
       },
       false},
      {"fault with an INT64_MIN stamp", Reason::kRobotFault,
       [](World& w) {
         w.state.fault = true;
         w.state.stamp_ns = INT64_MIN;
       },
       false},
      {"VL features stamped INT64_MIN", Reason::kFeaturesInvalid, [](World& w) { w.features.stamp_ns = INT64_MIN; },
       false},
      {"grounding stamped INT64_MIN", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->source_stamp_ns = INT64_MIN; }, true},
      {"grounding stamped INT64_MAX", Reason::kGroundingMalformed,
       [](World& w) { w.grounding->source_stamp_ns = INT64_MAX; }, true},
      {"pixel-mode point at u = 1e300", Reason::kGroundingOutsideImage,
       [](World& w) {
         w.set_points(1e300, 20, 40, 30);
         w.grounding->coord_mode = static_cast<std::uint8_t>(CoordMode::kPixels);
       },
       true},
      {"pixel-mode point at v = -1e300", Reason::kGroundingOutsideImage,
       [](World& w) {
         w.set_points(20, -1e300, 40, 30);
         w.grounding->coord_mode = static_cast<std::uint8_t>(CoordMode::kPixels);
       },
       true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    World w;
    ASSERT_TRUE(w.pipe);
    w.start_moving();
    c.make_bad(w);
    const TickReport& r = w.tick(c.send_grounding);
    expect_hold(r, c.reason, c.name);
    EXPECT_TRUE(r.publish) << c.name << ": the first blocked tick after motion must send a hold";
    // And it stays a hold for as long as the input is bad.
    for (int i = 0; i < 3; ++i) {
      const TickReport& again = w.tick();
      EXPECT_FALSE(again.motion) << c.name;
      EXPECT_NE(again.blocking, 0u) << c.name;
      EXPECT_FALSE(again.publish) << c.name << ": on_blocked: no_chunk publishes only the one stop hold";
    }
  }
}

TEST(PipelineTick, TheClockAgesInputsIntoStaleness) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  w.fake.now_ns += 96 * kMs;  // the state is now 101 ms old
  expect_hold(w.tick(), Reason::kStateStale, "aged state");
  w.state.stamp_ns = w.fake.now_ns;  // fresh again
  EXPECT_TRUE(w.tick().motion) << w.report->detail;
  w.fake.now_ns += 951 * kMs;  // features 1001 ms old
  w.state.stamp_ns = w.fake.now_ns;
  expect_hold(w.tick(), Reason::kFeaturesStale, "aged features");
}

TEST(PipelineTick, HoldOnBlockedPublishesEveryBlockedTick) {
  if (!model_available()) return;
  World w([](PipelineConfig* c) { c->hold_on_blocked = true; });
  ASSERT_TRUE(w.pipe);
  w.with_state = false;
  for (int i = 0; i < 3; ++i) {
    const TickReport& r = w.tick();
    expect_hold(r, Reason::kStateMissing, "no state");
    EXPECT_TRUE(r.publish);
  }
}

TEST(PipelineTick, StaleDepthDegradesButHeldTargetsStillMove) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  w.fake.now_ns = w.frame_stamp_ns + 501 * kMs;  // the newest depth frame is past the 500 ms limit
  w.state.stamp_ns = w.fake.now_ns;
  w.features.stamp_ns = w.fake.now_ns;
  const TickReport& r = w.tick();
  EXPECT_TRUE(r.motion) << r.detail;
  EXPECT_TRUE(has(r.reasons, Reason::kDepthStale));
  EXPECT_EQ(r.blocking, 0u);
  EXPECT_EQ(r.health, HealthState::kDegraded);
}

TEST(PipelineTick, RejectedGroundingClearsOrKeepsTheHeldTargetAsConfigured) {
  if (!model_available()) return;
  {
    World w;  // default: a rejected grounding clears the held targets
    ASSERT_TRUE(w.pipe);
    w.start_moving();
    w.set_points(50, 500, 800, 700);  // zero depth
    expect_hold(w.tick(true), Reason::kGroundingNoDepth, "clear");
    EXPECT_FALSE(w.report->has_targets);
    EXPECT_FALSE(w.report->grounding_accepted);
    EXPECT_EQ(w.report->rejected_inputs, 1u);
  }
  {
    World w([](PipelineConfig* c) { c->keep_grounding_on_reject = true; });
    ASSERT_TRUE(w.pipe);
    w.start_moving();
    const double held_x = w.report->target_point_m[0];
    w.set_points(50, 500, 800, 700);
    const TickReport& r = w.tick(true);
    EXPECT_TRUE(r.motion) << r.detail;
    EXPECT_TRUE(has(r.reasons, Reason::kGroundingNoDepth));  // said, but the old target is kept
    EXPECT_EQ(r.blocking, 0u);
    EXPECT_EQ(r.health, HealthState::kDegraded);
    EXPECT_EQ(r.target_point_m[0], held_x);
  }
}

TEST(PipelineTick, SubgoalSwitchesOnGraspAndRiseAndStaysLatched) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  const double target_y = w.report->chunk.target_point_m[1];
  EXPECT_EQ(w.report->subgoal, Subgoal::kReachTarget);
  // Closes on the object (sum 0.024 m: below 0.04, above fully shut), then rises 0.5 cm: still reaching.
  w.state.finger_width_m[0] = w.state.finger_width_m[1] = 0.012;
  EXPECT_FALSE(w.tick().subgoal_switched);
  w.state.tcp_position_m[2] = 0.305;
  EXPECT_FALSE(w.tick().subgoal_switched);
  EXPECT_EQ(w.report->subgoal, Subgoal::kReachTarget);
  // Past 1 cm: transport to the placement, whose point lies right of and below the target.
  w.state.tcp_position_m[2] = 0.315;
  const TickReport& r = w.tick();
  EXPECT_TRUE(r.subgoal_switched);
  EXPECT_TRUE(r.motion) << r.detail;
  EXPECT_EQ(r.subgoal, Subgoal::kTransportToPlacement);
  EXPECT_EQ(r.chunk.subgoal, Subgoal::kTransportToPlacement);
  EXPECT_EQ(r.chunk.target_point_m[1], r.placement_point_m[1]);
  EXPECT_LT(r.chunk.target_point_m[1], target_y - 0.05);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.chunk.displacement_m[i], r.placement_point_m[i] - w.state.tcp_position_m[i]);
  }
  // Latched: lowering and opening again do not switch back.
  w.state.tcp_position_m[2] = 0.29;
  w.state.finger_width_m[0] = w.state.finger_width_m[1] = 0.04;
  for (int i = 0; i < 3; ++i) {
    const TickReport& again = w.tick();
    EXPECT_FALSE(again.subgoal_switched);
    EXPECT_EQ(again.subgoal, Subgoal::kTransportToPlacement);
  }
}

TEST(PipelineTick, AGripperShutOnNothingDoesNotSwitch) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  w.state.finger_width_m[0] = w.state.finger_width_m[1] = 0.0005;  // fully shut: missed the object
  w.tick();
  w.state.tcp_position_m[2] = 0.35;
  const TickReport& r = w.tick();
  EXPECT_FALSE(r.subgoal_switched);
  EXPECT_EQ(r.subgoal, Subgoal::kReachTarget);
}

TEST(PipelineTick, ANewInstructionStartsAnEpisodeAndForgetsTheTargets) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  // Switch to placement first, so the reset is visible.
  w.state.finger_width_m[0] = w.state.finger_width_m[1] = 0.012;
  w.tick();
  w.state.tcp_position_m[2] = 0.32;
  ASSERT_TRUE(w.tick().subgoal_switched);

  w.instruction.episode_id = 2;
  w.features.episode_id = 2;
  w.state.tcp_position_m[2] = 0.3;
  w.state.finger_width_m[0] = w.state.finger_width_m[1] = 0.04;
  const TickReport& r = w.tick();
  EXPECT_TRUE(r.episode_started);
  EXPECT_EQ(r.episode_id, 2u);
  EXPECT_EQ(r.subgoal, Subgoal::kReachTarget);
  EXPECT_FALSE(r.has_targets);
  expect_hold(r, Reason::kGroundingMissing, "new episode without grounding");
  EXPECT_TRUE(r.publish);  // motion stopped: one hold
  // The previous episode's grounding is refused.
  w.grounding->episode_id = 1;
  expect_hold(w.tick(true), Reason::kGroundingOtherEpisode, "old episode's grounding");
  // Its own grounding moves again.
  w.set_points(600, 500, 800, 700);
  const TickReport& moved = w.tick(true);
  EXPECT_TRUE(moved.motion) << moved.detail;
  EXPECT_FALSE(moved.episode_started);
  EXPECT_EQ(moved.chunk.episode_id, 2u);
}

TEST(PipelineTick, GroundingIsLiftedWithTheDepthFrameNearestItsStamp) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  // History: the table at 0.8 m (stamp A, from the constructor), then at 0.6 m (B, 100 ms later).
  const std::int64_t a = w.frame_stamp_ns;
  const std::int64_t b = w.add_frame(600, a + 100 * kMs);
  w.fake.now_ns = b + 10 * kMs;
  w.state.stamp_ns = w.fake.now_ns;
  w.features.stamp_ns = w.fake.now_ns;

  w.set_points(600, 500, 800, 700);
  w.grounding->source_stamp_ns = a + 5 * kMs;  // within the 20 ms tolerance of A
  ASSERT_TRUE(w.tick(true).motion) << w.report->detail;
  EXPECT_NEAR(w.report->target_point_m[0], 0.8, 1e-3);

  w.grounding->source_stamp_ns = b - 5 * kMs;  // nearest B
  ASSERT_TRUE(w.tick(true).motion) << w.report->detail;
  EXPECT_NEAR(w.report->target_point_m[0], 0.6, 1e-3);

  w.grounding->source_stamp_ns = a + 50 * kMs;  // 50 ms from both: no frame
  expect_hold(w.tick(true), Reason::kGroundingNoFrame, "between frames");
  EXPECT_NE(std::string(w.report->detail).find("no depth frame within 20 ms"), std::string::npos) << w.report->detail;
}

TEST(PipelineTick, AFencedVlmReplyIsParsedAndLifted) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.set_reply(
      "```json\n[{\"point_2d\": [600, 500], \"label\": \"red cube\", \"role\": \"target\"},\n"
      " {\"point_2d\": [800, 700], \"label\": \"plate\", \"role\": \"placement\"}]\n```");
  const TickReport& r = w.tick(true);
  EXPECT_TRUE(r.motion) << r.detail;
  EXPECT_NEAR(r.target_point_m[0], 0.8, 1e-3);
}

TEST(PipelineTick, EveryPointFormatIsParsedByPointactdItselfAndMustAgreeWithThePoints) {
  if (!model_available()) return;
  const struct {
    vlm::ReplyFormat format;
    const char* reply;
  } replies[] = {
      {vlm::ReplyFormat::kQwen3Vl,
       "[{\"point_2d\": [600, 500], \"role\": \"target\"}, {\"point_2d\": [800, 700], \"role\": \"placement\"}]"},
      {vlm::ReplyFormat::kMolmo,
       "<point x=\"60\" y=\"50\" alt=\"cube\">cube</point><point x=\"80\" y=\"70\">plate</point>"},
      {vlm::ReplyFormat::kGeminiEr, "[{\"point\": [500, 600], \"label\": \"cube\"}, {\"point\": [700, 800]}]"},
  };
  for (const auto& k : replies) {
    SCOPED_TRACE(vlm::reply_format_name(k.format));
    World w;
    ASSERT_TRUE(w.pipe);
    // As the bridge sends it: the parsed points and the raw reply.
    w.set_points(600, 500, 800, 700);
    w.grounding->reply_format = static_cast<std::uint8_t>(k.format);
    w.grounding->reply_length = static_cast<std::uint32_t>(std::strlen(k.reply));
    std::memcpy(w.grounding->reply, k.reply, w.grounding->reply_length);
    const TickReport& r = w.tick(true);
    EXPECT_TRUE(r.motion) << r.detail;
    EXPECT_NEAR(r.target_point_m[0], 0.8, 1e-3);
    // Points that say something else than the reply: refused.
    World liar;
    ASSERT_TRUE(liar.pipe);
    liar.set_points(300, 500, 800, 700);
    liar.grounding->reply_format = static_cast<std::uint8_t>(k.format);
    liar.grounding->reply_length = static_cast<std::uint32_t>(std::strlen(k.reply));
    std::memcpy(liar.grounding->reply, k.reply, liar.grounding->reply_length);
    expect_hold(liar.tick(true), Reason::kGroundingMalformed, "points disagreeing with the reply");
    EXPECT_NE(std::string(liar.report->detail).find("disagree"), std::string::npos) << liar.report->detail;
  }
  World w;
  ASSERT_TRUE(w.pipe);
  w.set_reply(replies[0].reply);
  w.grounding->reply_format = 7;
  expect_hold(w.tick(true), Reason::kGroundingMalformed, "an unknown reply format");
  // A Qwen3-VL reply declared as Gemini's is not read as Gemini's.
  w.set_reply(replies[0].reply);
  w.grounding->reply_format = static_cast<std::uint8_t>(vlm::ReplyFormat::kGeminiEr);
  expect_hold(w.tick(true), Reason::kGroundingMalformed, "a reply in another format than declared");
}

TEST(PipelineTick, SameInputsGiveBitIdenticalChunksAndTheShutdownHoldContinuesTheSequence) {
  if (!model_available()) return;
  World a, b;
  ASSERT_TRUE(a.pipe && b.pipe);
  for (int i = 0; i < 3; ++i) {
    const TickReport& ra = a.tick(i == 0);
    const TickReport& rb = b.tick(i == 0);
    ASSERT_TRUE(ra.motion && rb.motion);
    // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison): bit-identical is the claim, not equal values
    EXPECT_EQ(std::memcmp(ra.chunk.actions, rb.chunk.actions, sizeof ra.chunk.actions), 0) << "tick " << i;
  }
  const std::uint64_t last = a.report->chunk.seq;
  const ActionChunk hold = a.pipe->shutdown_hold();
  EXPECT_EQ(hold.kind, ChunkKind::kHold);
  EXPECT_GT(hold.seq, last);
  EXPECT_EQ(hold.episode_id, 1u);
  EXPECT_EQ(hold.horizon, 0);
}

TEST(PipelineTick, CreateRefusesModelsThatDoNotFitTheRobot) {
  if (!model_available()) return;
  FakeClock fake;
  kernels::ThreadPool pool(1);
  std::string err;
  auto load = [&] {
    return models::Gr00tHead::load(model_path(), -1, kernels::Isa::kScalar, 32, 1, &err, models::Precision::kInt8);
  };
  models::DeviceModel model;
  ASSERT_TRUE(models::open_device_model(model_path(), &model).is_ok());
  const Normalization norm = model.info.normalization;
  std::unique_ptr<Pipeline> pipe;
  Normalization six_d = norm;
  six_d.state_min.resize(6);
  Status st = Pipeline::create(PipelineConfig{}, test_calibration(), load(), six_d, &pool, fake.clock(), &pipe);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("8-D robot state"), std::string::npos) << st.message();
  PipelineConfig wide;
  wide.action_dim = 30;
  st = Pipeline::create(wide, test_calibration(), load(), norm, &pool, fake.clock(), &pipe);
  EXPECT_NE(std::string(st.message()).find("action.dim 30"), std::string::npos) << st.message();
  st = Pipeline::create(PipelineConfig{}, test_calibration(), std::unique_ptr<models::Gr00tHead>(), norm, &pool,
                        fake.clock(), &pipe);
  EXPECT_FALSE(st.is_ok());
  EXPECT_EQ(pipe, nullptr);
}

TEST(PipelineTick, StatisticsThatCannotUnnormaliseAreRefusedAtLoad) {
  if (!model_available()) return;
  FakeClock fake;
  kernels::ThreadPool pool(1);
  models::DeviceModel model;
  ASSERT_TRUE(models::open_device_model(model_path(), &model).is_ok());
  const Normalization good = model.info.normalization;
  auto create = [&](const Normalization& n) {
    std::unique_ptr<models::Gr00tHead> head;
    EXPECT_TRUE(models::Gr00tHead::load(model, kernels::Isa::kScalar, 32, 1, models::Precision::kInt8, &head).is_ok());
    std::unique_ptr<Pipeline> pipe;
    return Pipeline::create(PipelineConfig{}, test_calibration(), std::move(head), n, &pool, fake.clock(), &pipe);
  };
  Normalization huge = good;  // (y + 1) / 2 · (max − min) overflows: inf, or −nan when the head outputs −1
  huge.action_min[0] = -1e308;
  huge.action_max[0] = 1e308;
  Normalization inf = good;
  inf.action_max[2] = INFINITY;
  Normalization nan = good;
  nan.state_min[3] = std::nan("");
  Normalization reversed = good;
  reversed.action_min[6] = 0.1;
  for (const Normalization* n : {&huge, &inf, &nan, &reversed}) {
    const Status st = create(*n);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << st.message();
    EXPECT_NE(std::string(st.message()).find("normalization"), std::string::npos) << st.message();
  }
  Normalization constant = good;  // a constant dimension is real data, not an error
  constant.action_min[5] = constant.action_max[5] = 0.0;
  EXPECT_TRUE(create(constant).is_ok());
  // The statistics file itself: values near DBL_MAX, YAML's .inf/.nan (it is JSON, not YAML), overflow.
  const struct {
    const char* text;
    const char* expect;
  } files[] = {
      {R"({"state": {"eef": {"min": [0], "max": [1]}}, "action": {"eef": {"min": [-1e308], "max": [1e308]}}})",
       "not a finite number"},
      {R"({"state": {"eef": {"min": [0], "max": [1]}}, "action": {"eef": {"min": [-.inf], "max": [1]}}})",
       "not valid JSON"},
      {R"({"state": {"eef": {"min": [0], "max": [.nan]}}, "action": {"eef": {"min": [0], "max": [1]}}})",
       "not valid JSON"},
      {R"({"state": {"eef": {"min": [0], "max": [1e999]}}, "action": {"eef": {"min": [0], "max": [1]}}})",
       "not valid JSON"},
      {R"({"state": {"eef": {"min": [0], "max": ["1"]}}, "action": {"eef": {"min": [0], "max": [1]}}})",
       "not a number"},
  };
  for (const auto& f : files) {
    Normalization n;
    const Status st = models::parse_normalization(f.text, &n);
    EXPECT_FALSE(st.is_ok()) << f.text;
    EXPECT_NE(std::string(st.message()).find(f.expect), std::string::npos) << st.message();
  }
}

TEST(PipelineTick, EveryEnvelopeViolationIsAHoldWithItsOwnReason) {
  if (!model_available()) return;
  struct Case {
    const char* name;
    std::function<void(PipelineConfig*)> tweak;
    Reason reason;
  };
  const Case cases[] = {
      // The arm is at x = 0.4: every step target of the chunk lies outside a box starting at 0.5.
      {"target outside the workspace", [](PipelineConfig* c) { c->envelope.workspace_min_m[0] = 0.5; },
       Reason::kOutsideWorkspace},
      {"step above the per-step limit", [](PipelineConfig* c) { c->envelope.max_step_translation_m = 1e-4; },
       Reason::kStepLimit},
      {"speed above the limit", [](PipelineConfig* c) { c->envelope.max_speed_mps = 1e-3; }, Reason::kStepLimit},
      {"turn above the limit", [](PipelineConfig* c) { c->envelope.max_step_rotation_rad = 1e-4; }, Reason::kStepLimit},
      {"gripper outside its range",
       [](PipelineConfig* c) {
         c->envelope.gripper_min_m = 0.09;
         c->envelope.gripper_max_m = 0.1;
       },
       Reason::kGripperRange},
  };
  for (const Case& k : cases) {
    World w(k.tweak);
    ASSERT_TRUE(w.pipe);
    const TickReport& r = w.tick(true);
    expect_hold(r, k.reason, k.name);
    EXPECT_NE(std::string(r.detail).find("safety envelope"), std::string::npos) << r.detail;
    EXPECT_EQ(r.chunk.valid_until_ns, 0) << k.name;
    EXPECT_EQ(r.envelope_violations, 1u) << k.name;
  }
}

// A copy of the fixture whose action decoder's output weights are all 3e38: finite (the loader accepts
// them), but the decoder's sums overflow, so the head's chunk holds infinities and NaNs.
std::string overflowing_model() {
  std::string bytes;
  EXPECT_TRUE(core::read_file(model_path(), &bytes).is_ok());
  std::uint64_t header = 0;
  std::memcpy(&header, bytes.data(), sizeof header);
  const std::string json = bytes.substr(8, header);
  const std::string key = "\"action_head.action_decoder.layer2.weight\"";
  const std::size_t at = json.find(key);
  EXPECT_NE(at, std::string::npos);
  const std::size_t offs = json.find("data_offsets", at);
  const std::size_t lb = json.find('[', offs);
  const std::size_t begin = std::stoull(json.substr(lb + 1)), end = std::stoull(json.substr(json.find(',', lb) + 1));
  const float huge = 3e38f;
  for (std::size_t b = begin; b + 4 <= end; b += 4) std::memcpy(&bytes[8 + header + b], &huge, 4);
  std::string path = ::testing::TempDir() + "/overflowing_model.safetensors";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  EXPECT_NE(f, nullptr) << path;
  if (f == nullptr) return path;  // the load then fails and says so
  EXPECT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  std::fclose(f);
  return path;
}

TEST(PipelineTick, ANanFromTheHeadIsAFaultAndNeverAChunk) {
  if (!model_available()) return;
  World w({}, models::Precision::kInt8, overflowing_model());
  ASSERT_TRUE(w.pipe);
  const TickReport& r = w.tick(true);
  expect_hold(r, Reason::kHeadFailed, "head output overflows");
  EXPECT_NE(std::string(r.detail).find("NaN or infinity"), std::string::npos) << r.detail;
  EXPECT_EQ(r.health, HealthState::kFault);
  for (double v : r.chunk.target_point_m) EXPECT_TRUE(std::isfinite(v));
}

TEST(PipelineTick, AHoldCarriesAValidReferencePoseOrNone) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  // Blocked by something else, with a good state: the hold's reference is that state.
  w.with_features = false;
  const TickReport& good = w.tick();
  EXPECT_FALSE(good.motion);
  EXPECT_TRUE(good.chunk.reference_valid);
  EXPECT_EQ(good.chunk.reference_position_m[0], 0.4);
  w.with_features = true;
  // A NaN, stale, or faulted state is no reference: none, and zeros.
  const std::function<void(World&)> bad[] = {
      [](World& x) { x.state.tcp_position_m[0] = std::nan(""); },
      [](World& x) { x.state.stamp_ns = kT0 - 500 * kMs; },
      [](World& x) { x.state.estop = true; },
  };
  for (const auto& make_bad : bad) {
    const RobotState saved = w.state;
    make_bad(w);
    const TickReport& r = w.tick();
    EXPECT_FALSE(r.motion);
    EXPECT_FALSE(r.chunk.reference_valid);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.chunk.reference_position_m[i], 0.0);
      EXPECT_EQ(r.chunk.reference_rotvec_rad[i], 0.0);
    }
    w.state = saved;
  }
}

TEST(PipelineTick, AGroundingOlderThanItsLimitBlocksMotion) {
  if (!model_available()) return;
  World w([](PipelineConfig* c) { c->grounding_max_age_ns = 2'000 * kMs; });
  ASSERT_TRUE(w.pipe);
  w.start_moving();
  // State and features stay fresh; only the grounding's image ages past 2 s.
  w.fake.now_ns += 2'100 * kMs;
  w.state.stamp_ns = w.fake.now_ns - 5 * kMs;
  w.features.stamp_ns = w.fake.now_ns - 50 * kMs;
  const TickReport& r = w.tick();
  expect_hold(r, Reason::kGroundingStale, "2.1 s old grounding");
  EXPECT_TRUE(r.publish);
  EXPECT_TRUE(r.has_targets);  // still reported, no longer followed
}

TEST(PipelineTick, AReusedEpisodeIdDoesNotBringBackAnOldTarget) {
  if (!model_available()) return;
  World w;
  ASSERT_TRUE(w.pipe);
  w.start_moving();  // episode 1, grounded on the image at kT0 − 30 ms
  const Grounding old = *w.grounding;
  auto advance = [&w](std::int64_t dt) {
    w.fake.now_ns += dt;
    w.state.stamp_ns = w.fake.now_ns - 5 * kMs;
    w.features.stamp_ns = w.fake.now_ns - 50 * kMs;
  };
  advance(3'000 * kMs);
  w.instruction.episode_id = w.features.episode_id = 2;
  expect_hold(w.tick(), Reason::kGroundingMissing, "episode 2");
  // The operator reuses id 1, and the old reply for it arrives again (a bridge re-sending, a replayed
  // sample). Its depth frame is still in the history, but the image predates the episode.
  advance(3'000 * kMs);
  w.instruction.episode_id = w.features.episode_id = 1;
  expect_hold(w.tick(), Reason::kGroundingMissing, "episode 1 again");
  *w.grounding = old;
  const TickReport& r = w.tick(true);
  expect_hold(r, Reason::kGroundingStale, "the old reply for episode 1");
  EXPECT_FALSE(r.has_targets);
}

TEST(PipelineTick, TheReportAsksForAGroundingWhileThereIsNoUsableOne) {
  if (!model_available()) return;
  World w([](PipelineConfig* c) { c->grounding_max_age_ns = 2'000 * kMs; });
  ASSERT_TRUE(w.pipe);
  EXPECT_TRUE(w.tick().grounding_needed) << "none yet";
  w.set_reply("The cube is left of the plate.");
  EXPECT_TRUE(w.tick(true).grounding_needed) << "a refused reply";
  w.set_points(600, 500, 800, 700);
  EXPECT_FALSE(w.tick(true).grounding_needed) << "a good one";
  w.with_features = false;
  EXPECT_FALSE(w.tick().grounding_needed) << "blocked, but not for want of a grounding";
  w.with_features = true;
  w.fake.now_ns += 2'100 * kMs;
  w.state.stamp_ns = w.fake.now_ns - 5 * kMs;
  w.features.stamp_ns = w.fake.now_ns - 50 * kMs;
  EXPECT_TRUE(w.tick().grounding_needed) << "stale";
}

TEST(PipelineTick, ChunksSayUntilWhenTheyMayRun) {
  if (!model_available()) return;
  World w([](PipelineConfig* c) { c->chunk_validity_ns = 250 * kMs; });
  ASSERT_TRUE(w.pipe);
  const TickReport& r = w.tick(true);
  ASSERT_TRUE(r.motion) << r.detail;
  EXPECT_EQ(r.chunk.valid_until_ns, r.chunk.observation_stamp_ns + 250 * kMs);
  World longer([](PipelineConfig* c) { c->chunk_validity_ns = 10'000 * kMs; });  // capped at the horizon
  ASSERT_TRUE(longer.pipe);
  const TickReport& l = longer.tick(true);
  ASSERT_TRUE(l.motion) << l.detail;
  EXPECT_NEAR(static_cast<double>(l.chunk.valid_until_ns - l.chunk.observation_stamp_ns), 600 * kMs, 1e3);
}

TEST(Reasons, EveryBitHasAStableNameAndTextListsThemInOrder) {
  for (int b = 0; b < kNumReasons; ++b) EXPECT_STRNE(reason_name(b), "unknown") << b;
  EXPECT_STREQ(reason_name(kNumReasons), "unknown");
  EXPECT_STREQ(reason_name(-1), "unknown");
  char text[64];
  reasons_to_text(bit(Reason::kStateStale) | bit(Reason::kGroundingMissing), text, sizeof text);
  EXPECT_STREQ(text, "state_stale,grounding_missing");
  char tiny[16];
  reasons_to_text(bit(Reason::kStateStale) | bit(Reason::kGroundingMissing), tiny, sizeof tiny);
  EXPECT_STREQ(tiny, "state_stale");  // never half a name
}

}  // namespace
}  // namespace pointact::pipeline
