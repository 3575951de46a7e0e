#include "pointact/node/node_config.h"

#include <gtest/gtest.h>

namespace pointact::node {
namespace {

std::string parse(const std::string& text, NodeConfig* c) {
  return parse_node_config(text, "pointactd.yaml", "/cfg", c).message();
}

TEST(NodeConfig, MinimalConfigGetsDocumentedDefaultsAndResolvedPaths) {
  NodeConfig c;
  ASSERT_EQ(parse("model:\n  path: m.safetensors\ncalibration: /etc/cal.yaml\n", &c), "");
  EXPECT_EQ(c.model_path, "/cfg/m.safetensors");
  EXPECT_EQ(c.calibration_path, "/etc/cal.yaml");
  EXPECT_EQ(c.precision, "int8");
  EXPECT_EQ(c.dds.profile, "loopback");
  EXPECT_EQ(c.sensor_source, "none");
  EXPECT_DOUBLE_EQ(c.rate_hz, 10);
  EXPECT_FALSE(c.pipeline.hold_on_blocked);
}

TEST(NodeConfig, ShippedExampleParses) {
  NodeConfig c;
  EXPECT_TRUE(load_node_config(POINTACT_EXAMPLE_CONFIG, &c).is_ok());
  EXPECT_EQ(c.sensor_source, "replay");
  EXPECT_TRUE(c.realtime.cpus.empty());
  // The documented safety and liveness values are the defaults.
  const NodeConfig d;
  EXPECT_EQ(c.pipeline.envelope.max_step_translation_m, d.pipeline.envelope.max_step_translation_m);
  EXPECT_EQ(c.pipeline.envelope.workspace_min_m[0], d.pipeline.envelope.workspace_min_m[0]);
  EXPECT_EQ(c.pipeline.envelope.gripper_max_m, d.pipeline.envelope.gripper_max_m);
  EXPECT_EQ(c.pipeline.grounding_max_age_ns, d.pipeline.grounding_max_age_ns);
  EXPECT_EQ(c.pipeline.chunk_validity_ns, 0);
  EXPECT_EQ(c.chunk_deadline_ns, d.chunk_deadline_ns);
  EXPECT_EQ(c.liveliness_lease_ns, d.liveliness_lease_ns);
}

TEST(NodeConfig, SafetySectionSetsTheEnvelope) {
  NodeConfig c;
  const std::string text =
      "model:\n  path: m.safetensors\ncalibration: c.yaml\nsafety:\n  workspace_min_m: [0.2, -0.3, 0.05]\n"
      "  workspace_max_m: [0.7, 0.3, 0.6]\n  max_step_translation_m: 0.02\n  gripper_max_m: 0.1\n"
      "  chunk_validity_ms: 400\nlimits:\n  grounding_max_age_ms: 5000\n";
  ASSERT_TRUE(parse_node_config(text, "pointactd.yaml", "/cfg", &c).is_ok());
  EXPECT_EQ(c.pipeline.envelope.workspace_min_m[2], 0.05);
  EXPECT_EQ(c.pipeline.envelope.workspace_max_m[1], 0.3);
  EXPECT_EQ(c.pipeline.envelope.max_step_translation_m, 0.02);
  EXPECT_EQ(c.pipeline.envelope.gripper_max_m, 0.1);
  EXPECT_EQ(c.pipeline.chunk_validity_ns, 400'000'000);
  EXPECT_EQ(c.pipeline.grounding_max_age_ns, 5'000'000'000);
}

// Lockstep hands ticks and time to the sim_tick publisher: every tick answers (blocked: a hold), and a
// secured (robot) participant refuses it; a baseline model without the spatial MLP is opt-in.
TEST(NodeConfig, LockstepAnswersEveryTickAndIsRefusedWithSecurity) {
  const std::string base = "model:\n  path: m.safetensors\ncalibration: c.yaml\n";
  NodeConfig c;
  ASSERT_EQ(parse(base + "control:\n  mode: lockstep\n", &c), "");
  EXPECT_EQ(c.control_mode, "lockstep");
  EXPECT_TRUE(c.pipeline.hold_on_blocked);
  EXPECT_FALSE(c.pipeline.allow_no_spatial_mlp);
  NodeConfig s;
  const std::string err =
      parse(base + "dds:\n  security:\n    dir: /sec\n    role: pointactd\ncontrol:\n  mode: lockstep\n", &s);
  EXPECT_NE(err.find("control.mode"), std::string::npos) << err;
  EXPECT_NE(err.find("runs only on dds.profile loopback without dds.security"), std::string::npos) << err;
  NodeConfig r;
  const std::string on_robot = parse(base + "dds:\n  profile: robot\ncontrol:\n  mode: lockstep\n", &r);
  EXPECT_NE(on_robot.find("control.mode"), std::string::npos) << on_robot;
  NodeConfig b;
  ASSERT_EQ(parse("model:\n  path: m.safetensors\n  allow_no_spatial_mlp: true\ncalibration: c.yaml\n", &b), "");
  EXPECT_TRUE(b.pipeline.allow_no_spatial_mlp);
}

TEST(NodeConfig, ErrorsNameFileLineAndField) {
  const std::string base = "model:\n  path: m.safetensors\ncalibration: c.yaml\n";
  const struct {
    std::string text, expect;
  } cases[] = {
      {base + "contrl:\n  rate_hz: 5\n", "contrl"},
      {base + "control:\n  rate_hz: -5\n", "control.rate_hz"},
      {base + "control:\n  mode: fast\n", "control.mode"},
      {base + "control:\n  on_blocked: stop\n", "control.on_blocked"},
      {base + "depth:\n  window_px: 6\n", "must be odd"},
      {base + "subgoal:\n  empty_width_m: 0.05\n", "must be below closed_width_m"},
      {base + "sensor:\n  source: replay\n", "sensor.replay"},
      {base + "realtime:\n  cpus: \"1,x\"\n", "realtime.cpus"},
      {base + "model:\n  path: x\n", "model"},
      {"calibration: c.yaml\n", "model"},
      {base + "dds:\n  domain: 500\n", "dds.domain"},
      {"model: [1, 2\n", "pointactd.yaml"},
      {base + "safety:\n  workspace_min_m: [0.5, 0, 0]\n  workspace_max_m: [0.4, 1, 1]\n", "safety.workspace_max_m"},
      {base + "safety:\n  workspace_min_m: [0.5, 0]\n", "safety.workspace_min_m"},
      {base + "safety:\n  max_speed_mps: .inf\n", "safety.max_speed_mps"},
      {base + "safety:\n  max_step_translation_m: 0\n", "safety.max_step_translation_m"},
      {base + "safety:\n  gripper_min_m: 0.09\n", "safety.gripper_max_m"},
      {base + "safety:\n  max_jerk: 1\n", "safety.max_jerk"},
      {base + "limits:\n  grounding_max_age_ms: -1\n", "limits.grounding_max_age_ms"},
      {base + "dds:\n  chunk_deadline_ms: 50\n", "dds.chunk_deadline_ms"},
      // Values that overflowed or degenerated before they reached a range check (found in review).
      {base + "limits:\n  grounding_max_age_ms: 1e300\n", "limits.grounding_max_age_ms': expected a number in [1, "},
      {base + "limits:\n  state_max_age_ms: 1e19\n", "limits.state_max_age_ms': expected a number in [1, 10000]"},
      {base + "dds:\n  liveliness_lease_ms: 1e300\n", "dds.liveliness_lease_ms': expected a number in"},
      {base + "control:\n  rate_hz: 1e-300\n", "control.rate_hz': expected a number in [0.1, 200]"},
      {base + "health:\n  rate_hz: 1e-9\n", "health.rate_hz': expected a number in [0.1, 100]"},
      {base + "vlm_image:\n  rate_hz: 1e300\n", "vlm_image.rate_hz': expected a number in [0, 100]"},
      {base + "control:\n  dt_s: 1e-30\n", "control.dt_s': expected a number in"},
      // A key that is not a plain name used to escape as yaml-cpp's exception and end the process.
      {base + "control:\n  ? [rate_hz, mode]\n  : 5\n", "control': a key must be a plain name"},
      {base + "? {a: 1}\n: 2\n", "document: a key must be a plain name"},
  };
  for (const auto& c : cases) {
    NodeConfig cfg;
    const std::string err = parse(c.text, &cfg);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
    EXPECT_NE(err.find("pointactd.yaml"), std::string::npos) << err;
  }
}

}  // namespace
}  // namespace pointact::node
