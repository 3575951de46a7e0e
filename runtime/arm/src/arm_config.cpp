#include "pointact/arm/arm_config.h"

#include <algorithm>

#include "pointact/config/yaml_reader.h"
#include "pointact/core/file_io.h"
#include "pointact/dds/dds_config.h"
#include "pointact/msgs/msgs.h"
#include "pointact/safety/envelope_config.h"

namespace pointact::arm {

namespace {}  // namespace

Status parse_arm_config(const std::string& text, const std::string& file, ArmConfig* c) {
  const std::size_t slash = file.rfind('/');
  const std::string base = slash == std::string::npos ? "" : file.substr(0, slash);
  using config::MapReader;
  c->pose_topic = msgs::kArmTargetPoseTopic;
  c->gripper_topic = msgs::kArmGripperTopic;
  try {
    MapReader root(config::parse_yaml(text, file), "", file);
    if (root.has("executor")) {
      MapReader m = root.map("executor");
      ExecutorConfig& e = c->executor;
      if (m.has("rate_hz")) e.rate_hz = m.in_range("rate_hz", 30, 1000);
      if (m.has("blend"))
        e.blend = m.choice("blend", {"none", "crossfade"}) == "none" ? BlendMode::kNone : BlendMode::kCrossfade;
      if (m.has("blend_window_s")) e.blend_window_s = m.in_range("blend_window_s", 0.001, 10);
      if (m.has("watchdog_ms")) e.watchdog_ns = m.duration_ms("watchdog_ms", 1, 10'000);
      if (m.has("max_future_ms")) e.max_future_ns = m.duration_ms("max_future_ms", 0, 10'000);
      if (m.has("max_speed_mps")) e.max_speed_mps = m.positive("max_speed_mps");
      if (m.has("max_accel_mps2")) e.max_accel_mps2 = m.positive("max_accel_mps2");
      if (m.has("max_rot_speed_radps")) e.max_rot_speed_radps = m.positive("max_rot_speed_radps");
      if (m.has("max_rot_accel_radps2")) e.max_rot_accel_radps2 = m.positive("max_rot_accel_radps2");
      if (m.has("gripper_speed_mps")) e.gripper_speed_mps = m.positive("gripper_speed_mps");
      if (m.has("max_reference_offset_m")) e.max_reference_offset_m = m.positive("max_reference_offset_m");
      if (m.has("stats_window_s")) c->stats_window_s = m.in_range("stats_window_s", 1, 86'400);
      m.finish();
    }
    if (root.has("safety")) {
      MapReader m = root.map("safety");
      safety::read_envelope(m, &c->executor.envelope);
      m.finish();
    }
    if (root.has("dds")) {
      MapReader m = root.map("dds");
      dds::read_dds_section(m, base, &c->dds);
      m.finish();
    }
    if (root.has("output")) {
      MapReader m = root.map("output");
      if (m.has("pose_topic")) c->pose_topic = m.string("pose_topic");
      if (m.has("gripper_topic")) c->gripper_topic = m.string("gripper_topic");
      if (m.has("frame_id")) c->frame_id = m.string("frame_id");
      m.finish();
    }
    root.finish();
  } catch (const config::YamlError& e) {
    return Status::error(StatusCode::kFormat, "%s", e.what());
  }
  const Status st = validate_executor_config(c->executor);
  if (!st.is_ok()) return Status::error(StatusCode::kInvalidArgument, "%s: %s", file.c_str(), st.message());
  return Status::ok();
}

Status load_arm_config(const std::string& path, ArmConfig* out) {
  std::string text;
  POINTACT_RETURN_IF_ERROR(core::read_file(path, &text));
  return parse_arm_config(text, path, out);
}

}  // namespace pointact::arm
