// pointact-arm's configuration file (YAML; every key documented in firmware/pointact-arm/pointact-arm.yaml,
// unknown keys are errors): the executor, the envelope (the same `safety:` keys as pointactd's), DDS and
// the output topics.
#pragma once

#include <string>

#include "pointact/arm/executor_config.h"
#include "pointact/core/status.h"
#include "pointact/dds/participant.h"

namespace pointact::arm {

struct ArmConfig {
  ExecutorConfig executor;
  dds::DdsSettings dds;
  std::string pose_topic;     ///< geometry_msgs/PoseStamped target (default msgs::kArmTargetPoseTopic)
  std::string gripper_topic;  ///< std_msgs/Float64 gripper width (default msgs::kArmGripperTopic)
  std::string frame_id = "base";
  double stats_window_s = 600;  ///< seconds of setpoint periods kept for the jitter figures
};

/// Reads and validates `path` ("file:line: field 'a.b': ..." on errors).
Status load_arm_config(const std::string& path, ArmConfig* out);
/// The same from text (named `file` in messages).
Status parse_arm_config(const std::string& text, const std::string& file, ArmConfig* out);

}  // namespace pointact::arm
