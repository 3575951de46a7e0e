#include "pointact/rig/arm_sim.h"

#include <algorithm>
#include <cmath>

#include "pointact/safety/rotation.h"

namespace pointact::rig {

ArmSim::ArmSim(const ArmConfig& config, const Eigen::Vector3d& start) : config_(config), p_(start) {
  width_ = width_cmd_ = config.max_width_m;
}

void ArmSim::reset(const Eigen::Vector3d& p) {
  p_ = p;
  R_.setIdentity();
  width_ = width_cmd_ = config_.max_width_m;
  have_chunk_ = have_setpoint_ = false;
  carried_ = -1;
  phase_ = kAbove;
  trajectory_.clear();
  last_record_t_ = -1;
}

void ArmSim::on_chunk(const msgs::ActionChunk& c) {
  chunk_ = c;
  have_chunk_ = true;
}

void ArmSim::command(const arm::Setpoint& sp) {
  setpoint_ = sp;
  have_setpoint_ = true;
}

void ArmSim::move_towards(const Eigen::Vector3d& target, double dt) {
  const Eigen::Vector3d d = target - p_;
  const double step = config_.max_speed_mps * dt;
  p_ = d.norm() <= step ? target : p_ + d.normalized() * step;
}

void ArmSim::servo(double dt) {
  if (!have_chunk_ || chunk_.kind != static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) return;
  const Eigen::Vector3d target(chunk_.target_point_m[0], chunk_.target_point_m[1], chunk_.target_point_m[2]);
  const bool placing = chunk_.subgoal == static_cast<std::uint8_t>(msgs::Subgoal::kTransportToPlacement);
  const Eigen::Vector3d up(0, 0, 1);
  phase_t_ += dt;
  auto reach = [&](const Eigen::Vector3d& goal, double tol_m, Phase next) {
    move_towards(goal, dt);
    if ((p_ - goal).norm() < tol_m) phase_ = next, phase_t_ = 0;
  };
  switch (phase_) {
    case kAbove:
      if (!placing) reach(target + 0.10 * up, 0.005, kDescend);
      break;
    case kDescend:
      reach(target - 0.02 * up, 0.003, kClose);
      break;
    case kClose:
      width_cmd_ = 0;
      if (phase_t_ > 0.6) phase_ = kLift, phase_t_ = 0;
      break;
    case kLift:
      move_towards(target + 0.12 * up, dt);  // pointactd switches to placement once the object rose 1 cm
      if (placing) phase_ = kAbovePlace, phase_t_ = 0;
      break;
    case kAbovePlace:
      if (placing) reach(target + 0.15 * up, 0.005, kLower);
      break;
    case kLower:
      reach(target + 0.06 * up, 0.003, kOpen);
      break;
    case kOpen:
      width_cmd_ = config_.max_width_m;
      if (phase_t_ > 0.6) phase_ = kRetreat, phase_t_ = 0;
      break;
    case kRetreat:
      phase_ = kDone;
      break;  // released: the episode's motion is over
    case kDone:
      break;
  }
}

void ArmSim::step(double t, double dt, Scene* scene) {
  if (mode_ == ArmMode::kServoToTarget) {
    servo(dt);
  } else if (have_setpoint_) {
    p_ = Eigen::Vector3d(setpoint_.p_base_m[0], setpoint_.p_base_m[1], setpoint_.p_base_m[2]);
    const double* q = setpoint_.q_base_xyzw;
    R_ = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
    width_cmd_ = std::clamp(setpoint_.gripper_width_m, 0.0, config_.max_width_m);
  }

  // Gripper: moves towards the command, stops on a grasped body.
  double min_width = 0;
  if (carried_ >= 0) {
    min_width = std::min(scene->bodies[static_cast<std::size_t>(carried_)].size_m.x(),
                         scene->bodies[static_cast<std::size_t>(carried_)].size_m.y());
  }
  const double gstep = config_.gripper_speed_mps * dt;
  width_ = width_cmd_ < width_ ? std::max(width_cmd_, width_ - gstep) : std::min(width_cmd_, width_ + gstep);
  if (carried_ < 0 && width_cmd_ < width_ + 1e-9) {
    for (std::size_t i = 0; i < scene->bodies.size(); ++i) {
      const Body& b = scene->bodies[i];
      if (!b.graspable) continue;
      const Eigen::Vector3d c = b.T_base_body.translation();
      const double grip = std::min(b.size_m.x(), b.size_m.y());
      const Eigen::Vector3d d = p_ - c;
      // Fingers around the body (TCP within its footprint and height) and closed down to its width.
      if (std::hypot(d.x(), d.y()) < std::max(b.size_m.x(), b.size_m.y()) / 2 + 0.01 &&
          std::fabs(d.z()) < b.size_m.z() / 2 && width_ <= grip) {
        carried_ = static_cast<int>(i);
        carry_offset_ = c - p_;
        min_width = grip;
        break;
      }
    }
  }
  if (carried_ >= 0) {
    width_ = std::max(width_, min_width);
    Body& b = scene->bodies[static_cast<std::size_t>(carried_)];
    if (width_cmd_ > min_width + 0.005) {
      // Released: the body drops onto whatever is below it (a region or the table).
      const Eigen::Vector3d c = p_ + carry_offset_;
      double support = scene->table_top_z_m;
      for (const Body& r : scene->bodies) {
        if (!r.region) continue;
        const Eigen::Vector3d local = r.T_base_body.inverse() * c;
        const bool inside = r.shape == Shape::kBox
                                ? std::fabs(local.x()) < r.size_m.x() / 2 && std::fabs(local.y()) < r.size_m.y() / 2
                                : std::hypot(local.x(), local.y()) < r.size_m.x() / 2;
        if (inside) support = std::max(support, top_center(r).z());
      }
      b.T_base_body.translation() = Eigen::Vector3d(c.x(), c.y(), support + b.size_m.z() / 2);
      carried_ = -1;
    } else {
      b.T_base_body.translation() = p_ + carry_offset_;
    }
  }
  if (last_record_t_ < 0 || t - last_record_t_ >= 0.05) {
    trajectory_.push_back({t, p_, width_, carried_});
    last_record_t_ = t;
  }
}

void ArmSim::fill_state(msgs::RobotState* s) const {
  for (int i = 0; i < 3; ++i) s->tcp_position_m[i] = p_[i];
  const Eigen::Vector3d w = safety::rotvec_from_quaternion(Eigen::Quaterniond(R_));
  for (int i = 0; i < 3; ++i) s->tcp_rotvec_rad[i] = w[i];
  s->finger_width_m[0] = s->finger_width_m[1] = width_ / 2;
  s->num_joints = 0;
  s->flags = 0;
}

}  // namespace pointact::rig
