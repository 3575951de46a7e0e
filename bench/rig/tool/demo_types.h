// What the demo records per episode, for the printed report, report.json and the contact sheet.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pointact/rig/arm_sim.h"
#include "pointact/rig/blend_replay.h"
#include "pointact/rig/oracle.h"
#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"

namespace pointact::rig {

struct EpisodeSpec {
  std::string name, instruction, target, placement;
  Eigen::Vector2d objects_shift_m = Eigen::Vector2d::Zero();
  ArmMode mode = ArmMode::kServoToTarget;
  double max_s = 15;
  bool malformed_first = false;  ///< the VLM's first reply is broken (must give no motion)
  VlmRealism vlm;
  /// Chunk-executing episodes: SIGKILL pointactd once the executor has followed a chunk for 0.1 s, at
  /// this episode time at the earliest, at max_s − 1 at the latest (slow builds: ASan), and end the
  /// episode 1 s after the kill.
  double kill_pointactd_at_s = -1;
};

/// The arm-side executor's figures of a chunk-executing episode.
struct ArmFigures {
  bool ran = false;
  double period_p50_us = 0, period_p99_us = 0, period_max_us = 0;
  std::size_t periods = 0;
  double chunk_to_setpoint_p50_us = 0, chunk_to_setpoint_p99_us = 0;
  std::uint64_t accepted = 0, refused = 0, stops = 0, limited = 0, setpoints = 0;
  BoundaryAccel crossfade, no_blend, crossfade_unlimited, no_blend_unlimited;
  std::int64_t killed_mono_ns = 0;  ///< when pointactd was killed (0: it was not)
  double killed_at_s = -1;          ///< the episode time of the kill
  double kill_to_hold_ms = -1;      ///< from the kill to the executor's hold (−1: no hold)
  bool held_before_kill = false;    ///< the executor was holding already when pointactd was killed
  std::string stop_cause;
};

/// The executor settings of the rig's arm (the envelope matches the rig's pointactd config).
arm::ExecutorConfig rig_executor_config();

struct EpisodeResult {
  EpisodeSpec spec;
  std::uint64_t episode_id = 0;
  bool grounded = false;
  PixelPoint target_px, placement_px;
  Eigen::Vector3d truth_target_m = Eigen::Vector3d::Zero(), truth_placement_m = Eigen::Vector3d::Zero();
  bool have_target = false, have_placement = false;
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero(), placement_m = Eigen::Vector3d::Zero();
  double switch_time_s = -1;
  int chunks = 0, motion_chunks = 0;
  bool seq_increasing = true;
  std::vector<double> inference_us, chunk_age_ms;
  std::vector<double> grounding_latency_ms;  ///< request latency of each grounding pointact-vlm published
  std::uint32_t tick_p50_us = 0, tick_p99_us = 0;
  int malformed_sent = 0, motion_while_malformed = 0;
  bool malformed_reason_seen = false;
  Eigen::Vector3d final_tcp_m = Eigen::Vector3d::Zero(), final_object_m = Eigen::Vector3d::Zero();
  double object_to_placement_mm = -1;
  bool placed = false;  ///< released, resting on the placement, within 5 cm of its centre (the evaluation's rule)
  double duration_s = 0;
  RgbdFrame snapshot;
  Scene scene_at_grounding;
  std::vector<Eigen::Vector3d> tcp_path;
  ArmFigures arm;
};

double percentile(std::vector<double> v, double p);
bool write_contact_sheet(const std::string& path, const std::vector<EpisodeResult>& episodes, std::string* error);
bool write_report_json(const std::string& path, const std::vector<EpisodeResult>& episodes, const std::string& machine,
                       const std::string& renderer, const std::string& model, bool servo, std::string* error);

}  // namespace pointact::rig
