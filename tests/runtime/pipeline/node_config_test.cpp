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
