#include "pointact/rig/expert.h"

#include <algorithm>
#include <cmath>

namespace pointact::rig {

ScriptedExpert::ScriptedExpert(const ExpertConfig& c, const Eigen::Vector3d& target, const Eigen::Vector3d& place,
                               const Eigen::Vector3d& start, const Eigen::Vector3d& camera)
    : c_(c), target_(target), place_(place), p_(start), width_(c.open_width_m) {
  Eigen::Vector3d away = target - camera;
  away.z() = 0;
  grasp_ =
      target + (away.norm() > 1e-9 ? Eigen::Vector3d(away.normalized() * c.grasp_beyond_m) : Eigen::Vector3d::Zero());
}

const char* ScriptedExpert::phase_name() const {
  static const char* const kNames[] = {"approach", "descend", "settle",  "close", "lift", "carry",
                                       "lower",    "open",    "retreat", "hold",  "done"};
  static_assert(sizeof kNames / sizeof kNames[0] == kDone + 1, "a name per phase");
  return kNames[phase_];
}

Eigen::Vector3d ScriptedExpert::waypoint() const {
  const Eigen::Vector3d up(0, 0, 1);
  switch (phase_) {
    case kApproach:
      return grasp_ + c_.approach_above_m * up;
    case kDescend:
    case kSettle:
    case kClose:
      return grasp_ - c_.grasp_below_m * up;
    case kLift:
      return grasp_ + c_.lift_above_m * up;
    case kCarry:
      return place_ + c_.carry_above_m * up;
    case kLower:
    case kOpen:
      return place_ + c_.release_above_m * up;
    default:
      return place_ + c_.carry_above_m * up;
  }
}

void ScriptedExpert::next() {
  phase_ = static_cast<Phase>(phase_ + 1);
  phase_t_ = 0;
}

void ScriptedExpert::step(double dt) {
  if (phase_ == kDone) return;
  phase_t_ += dt;
  switch (phase_) {
    case kSettle:
      if (phase_t_ >= c_.settle_s) next();
      return;
    case kClose:
      width_ = 0;
      if (phase_t_ >= c_.close_s) next();
      return;
    case kOpen:
      width_ = c_.open_width_m;
      if (phase_t_ >= c_.open_s) next();
      return;
    case kHold:
      if (phase_t_ >= c_.hold_s) next();
      return;
    default:
      break;
  }
  // Trapezoidal profile along the straight line to the waypoint: the speed that still stops in time,
  // capped, reached within the acceleration limit.
  const Eigen::Vector3d to = waypoint() - p_;
  const double dist = to.norm();
  const double speed = std::min(c_.max_speed_mps, std::sqrt(2.0 * c_.max_accel_mps2 * dist));
  const Eigen::Vector3d v_des = dist > 1e-9 ? Eigen::Vector3d(to / dist * speed) : Eigen::Vector3d::Zero();
  Eigen::Vector3d dv = v_des - v_;
  const double max_dv = c_.max_accel_mps2 * dt;
  if (dv.norm() > max_dv) dv *= max_dv / dv.norm();
  v_ += dv;
  const Eigen::Vector3d step = v_ * dt;
  if (step.norm() >= dist || (dist < 1e-3 && v_.norm() < 0.02)) {
    p_ = waypoint();
    v_.setZero();
    next();
  } else {
    p_ += step;
  }
}

}  // namespace pointact::rig
