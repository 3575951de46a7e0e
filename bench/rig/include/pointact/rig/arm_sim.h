// A kinematic end effector standing in for the arm: follows the setpoints of the arm-side executor
// (runtime/arm, which turns pointactd's action chunks into them) as an ideal Cartesian controller would,
// moves its gripper at a finite speed, carries an object when the gripper closes on it, and records its
// trajectory. A scripted "servo to the published target" mode exists for demos while the head's weights
// are random.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pointact/arm/executor.h"
#include "pointact/msgs/msgs.h"
#include "pointact/rig/scene.h"

namespace pointact::rig {

struct ArmConfig {
  double max_speed_mps = 0.25;
  double max_rot_speed_radps = 1.5;
  double gripper_speed_mps = 0.1;
  double max_width_m = 0.08;  ///< fully open (sum of both fingers)
};

enum class ArmMode { kFollowSetpoints, kServoToTarget };

struct TrajectorySample {
  double t_s = 0;
  Eigen::Vector3d p_base_m = Eigen::Vector3d::Zero();
  double width_m = 0;
  int carried = -1;
};

class ArmSim {
 public:
  ArmSim(const ArmConfig& config, const Eigen::Vector3d& start_p_m);
  void set_mode(ArmMode m) { mode_ = m; }
  /// The executor's newest setpoint (kFollowSetpoints): the pose is reached at once, the gripper
  /// moves towards the width at its speed.
  void command(const arm::Setpoint& sp);
  /// The newest chunk's target point, for the scripted servo (kServoToTarget).
  void on_chunk(const msgs::ActionChunk& chunk);
  /// Advances dt_s; moves carried bodies in `scene`.
  void step(double t_s, double dt_s, Scene* scene);
  /// The RobotState pointactd reads (stamp set by the caller).
  void fill_state(msgs::RobotState* s) const;

  const Eigen::Vector3d& position() const { return p_; }
  double width() const { return width_; }
  int carried() const { return carried_; }
  const std::vector<TrajectorySample>& trajectory() const { return trajectory_; }
  bool servo_done() const { return phase_ == kDone; }
  void reset(const Eigen::Vector3d& p_m);

 private:
  enum Phase { kAbove, kDescend, kClose, kLift, kAbovePlace, kLower, kOpen, kRetreat, kDone };
  void servo(double dt_s);
  void move_towards(const Eigen::Vector3d& target, double dt_s);
  ArmConfig config_;
  ArmMode mode_ = ArmMode::kFollowSetpoints;
  Eigen::Vector3d p_;
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  double width_ = 0.08, width_cmd_ = 0.08;
  msgs::ActionChunk chunk_{};
  bool have_chunk_ = false;
  bool have_setpoint_ = false;
  arm::Setpoint setpoint_;
  int carried_ = -1;
  Eigen::Vector3d carry_offset_ = Eigen::Vector3d::Zero();
  Phase phase_ = kAbove;
  double phase_t_ = 0;
  std::vector<TrajectorySample> trajectory_;
  double last_record_t_ = -1;
};

}  // namespace pointact::rig
