#include "pointact/rig/arm_sim.h"

#include <algorithm>
#include <cmath>

namespace pointact::rig {

namespace {
Eigen::Matrix3d exp_so3(const double* w) {
  const Eigen::Vector3d v(w[0], w[1], w[2]);
  const double a = v.norm();
  return a < 1e-12 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, v / a).toRotationMatrix();
}
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

ArmSim::ArmSim(const ArmConfig& config, const Eigen::Vector3d& start) : config_(config), p_(start) {
  width_ = width_cmd_ = config.max_width_m;
}

void ArmSim::reset(const Eigen::Vector3d& p) {
  p_ = p;
  R_.setIdentity();
  width_ = width_cmd_ = config_.max_width_m;
  have_chunk_ = false;
  carried_ = -1;
  phase_ = kAbove;
  trajectory_.clear();
  last_record_t_ = -1;
}

void ArmSim::on_chunk(const msgs::ActionChunk& c, double t_s) {
  chunk_ = c;
  chunk_t0_ = t_s;
  have_chunk_ = true;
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
  } else if (have_chunk_ && chunk_.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion) && chunk_.horizon > 0) {
    // T_abs_k = T_ref · T_rel_k (method.md §3), k from the time since the chunk arrived; the last step holds.
    const int k = std::clamp(static_cast<int>((t - chunk_t0_) / std::max(1e-3f, chunk_.dt_s)), 0, chunk_.horizon - 1);
    const float* a = chunk_.actions + k * chunk_.action_dim;
    const Eigen::Matrix3d R_ref = exp_so3(chunk_.reference_rotvec_rad);
    const Eigen::Vector3d p_ref(chunk_.reference_position_m[0], chunk_.reference_position_m[1],
                                chunk_.reference_position_m[2]);
    const double rel_w[3] = {a[3], a[4], a[5]};
    const Eigen::Vector3d goal = p_ref + R_ref * Eigen::Vector3d(a[0], a[1], a[2]);
    const Eigen::Matrix3d R_goal = R_ref * exp_so3(rel_w);
    move_towards(goal, dt);
    const Eigen::Vector3d dw = log_so3(R_.transpose() * R_goal);
    const double max_a = config_.max_rot_speed_radps * dt;
    if (dw.norm() <= max_a) {
      R_ = R_goal;
    } else {
      const Eigen::Vector3d s = dw.normalized() * max_a;
      const double sw[3] = {s.x(), s.y(), s.z()};
      R_ = R_ * exp_so3(sw);
    }
    width_cmd_ = std::clamp(static_cast<double>(a[6]), 0.0, config_.max_width_m);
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
  const Eigen::Vector3d w = log_so3(R_);
  for (int i = 0; i < 3; ++i) s->tcp_rotvec_rad[i] = w[i];
  s->finger_width_m[0] = s->finger_width_m[1] = width_ / 2;
  s->num_joints = 0;
  s->flags = 0;
}

}  // namespace pointact::rig
