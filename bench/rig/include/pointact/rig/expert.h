// The scripted expert whose demonstrations the demo policy learns from: approach above the target,
// descend, close, lift, carry above the placement, lower, open, retreat, hold. Straight segments with a
// trapezoidal speed profile (speed- and acceleration-limited, at rest at every waypoint). It sees only
// what the policy sees: the target and placement points lifted from the VLM's pixels, never the truth.
#pragma once

#include <Eigen/Core>

namespace pointact::rig {

struct ExpertConfig {
  double max_speed_mps = 0.2;
  double max_accel_mps2 = 0.8;
  double approach_above_m = 0.10;  ///< above the target point before descending
  double grasp_below_m = 0.02;     ///< the TCP closes this far below the target point
  /// ... and this far beyond it, away from the camera: the grounded pixel lies on the object's
  /// camera-facing upper edge, and a grasp there is 1 cm from slipping off the near side.
  double grasp_beyond_m = 0.02;
  double lift_above_m = 0.12;     ///< above the target point after closing
  double carry_above_m = 0.15;    ///< above the placement point before lowering
  double release_above_m = 0.06;  ///< above the placement point where the gripper opens
  double settle_s = 0.3;          ///< at rest at the grasp point before closing: the close is decided standing still
  double close_s = 0.6, open_s = 0.6, hold_s = 1.0;
  double open_width_m = 0.08;
};

class ScriptedExpert {
 public:
  /// `camera_p_m`: where the camera is (base frame), for the grasp's "beyond".
  ScriptedExpert(const ExpertConfig& config, const Eigen::Vector3d& p_target_m, const Eigen::Vector3d& p_place_m,
                 const Eigen::Vector3d& start_p_m, const Eigen::Vector3d& camera_p_m);
  /// Advances dt_s: the commanded TCP position and gripper width move on.
  void step(double dt_s);
  const Eigen::Vector3d& p_cmd_m() const { return p_; }
  double width_cmd_m() const { return width_; }
  bool done() const { return phase_ == kDone; }
  const char* phase_name() const;

 private:
  enum Phase { kApproach, kDescend, kSettle, kClose, kLift, kCarry, kLower, kOpen, kRetreat, kHold, kDone };
  Eigen::Vector3d waypoint() const;
  void next();
  ExpertConfig c_;
  Eigen::Vector3d target_, place_, p_, v_ = Eigen::Vector3d::Zero(), grasp_;
  double width_;
  Phase phase_ = kApproach;
  double phase_t_ = 0;
};

}  // namespace pointact::rig
