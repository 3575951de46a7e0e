// pointact-arm's config file: the shipped example parses to the documented defaults, unknown keys and
// out-of-range values are errors naming the file, line and field.
#include "pointact/arm/arm_config.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace pointact::arm {
namespace {

TEST(ArmConfig, TheShippedExampleParsesToTheDefaults) {
  ArmConfig c;
  const Status st = load_arm_config(POINTACT_ARM_EXAMPLE_CONFIG, &c);
  ASSERT_TRUE(st.is_ok()) << st.message();
  const ExecutorConfig d;
  EXPECT_EQ(c.executor.rate_hz, d.rate_hz);
  EXPECT_EQ(c.executor.blend, d.blend);
  EXPECT_EQ(c.executor.blend_window_s, d.blend_window_s);
  EXPECT_EQ(c.executor.watchdog_ns, d.watchdog_ns);
  EXPECT_EQ(c.executor.max_accel_mps2, d.max_accel_mps2);
  EXPECT_EQ(c.executor.envelope.max_step_translation_m, d.envelope.max_step_translation_m);
  EXPECT_EQ(c.executor.envelope.workspace_max_m[2], d.envelope.workspace_max_m[2]);
  EXPECT_EQ(c.pose_topic, "rt/pointact/arm/target_pose");
  EXPECT_EQ(c.frame_id, "base");
}

TEST(ArmConfig, BadValuesAreErrorsAtStartUp) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"executor:\n  rate_hz: 5000\n", "a.yaml:2: field 'executor.rate_hz'"},
      {"executor:\n  rat_hz: 500\n", "executor.rat_hz"},
      {"executor:\n  blend: ensemble\n", "executor.blend"},
      {"executor:\n  watchdog_ms: 300\n  blend_window_s: 0.4\n", "blend_window_s"},
      {"executor:\n  max_accel_mps2: -2\n", "executor.max_accel_mps2"},
      {"safety:\n  workspace_min_m: [0, 0, 1]\n  workspace_max_m: [1, 1, 0.5]\n", "safety.workspace_max_m"},
      {"safety:\n  gripper_max_m: .inf\n", "safety.gripper_max_m"},
      {"dds:\n  domain: 300\n", "dds.domain"},
      {"executor:\n  watchdog_ms: 1e300\n", "executor.watchdog_ms': expected a number in [1, 10000]"},
      {"executor:\n  max_future_ms: 1e19\n", "executor.max_future_ms': expected a number in [0, 10000]"},
      {"? [executor]\n: 1\n", "document: a key must be a plain name"},
  };
  for (const Case& k : cases) {
    ArmConfig c;
    const Status st = parse_arm_config(k.text, "a.yaml", &c);
    EXPECT_FALSE(st.is_ok()) << k.text;
    EXPECT_NE(std::strstr(st.message(), k.expect), nullptr) << k.text << " → " << st.message();
  }
}

}  // namespace
}  // namespace pointact::arm
