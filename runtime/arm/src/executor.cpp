#include "pointact/arm/executor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pointact/core/clock.h"
#include "pointact/safety/rotation.h"

namespace pointact::arm {

namespace {

// The spatial rotation vector taking a to b (b = exp(w) · a).
Eigen::Vector3d spatial_delta(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return safety::rotvec_from_quaternion(b * a.conjugate());
}

Eigen::Quaterniond exp_rotvec(const Eigen::Vector3d& w) {
  const double v[3] = {w.x(), w.y(), w.z()};
  return safety::quaternion_from_rotvec(v);
}

Eigen::Vector3d cap_norm(const Eigen::Vector3d& v, double max_norm, bool* capped) {
  const double n = v.norm();
  if (n <= max_norm) return v;
  *capped = true;
  return v * (max_norm / n);
}

// A smooth 0 → 1 weight (zero slope at both ends: the blend adds no velocity step of its own).
double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

const char* exec_state_name(ExecState s) {
  switch (s) {
    case ExecState::kNoPose:
      return "no_pose";
    case ExecState::kHolding:
      return "holding";
    case ExecState::kTracking:
      return "tracking";
    case ExecState::kStopping:
      return "stopping";
  }
  return "unknown";
}

const char* exec_event_name(ExecEvent e) {
  switch (e) {
    case ExecEvent::kNone:
      return "none";
    case ExecEvent::kHoldChunk:
      return "hold_chunk";
    case ExecEvent::kWatchdog:
      return "watchdog";
    case ExecEvent::kChunkExpired:
      return "chunk_expired";
    case ExecEvent::kSourceLost:
      return "source_lost";
    case ExecEvent::kStale:
      return "stale_seq";
    case ExecEvent::kFromTheFuture:
      return "from_the_future";
    case ExecEvent::kAlreadyExpired:
      return "already_expired";
    case ExecEvent::kMalformed:
      return "malformed";
    case ExecEvent::kEnvelope:
      return "envelope";
    case ExecEvent::kNoMeasuredPose:
      return "no_measured_pose";
    case ExecEvent::kReferenceFar:
      return "reference_far";
    case ExecEvent::kShutdown:
      return "shutdown";
  }
  return "unknown";
}

Status Executor::create(const ExecutorConfig& config, Executor* out) {
  POINTACT_RETURN_IF_ERROR(validate_executor_config(config));
  *out = Executor();
  out->cfg_ = config;
  return Status::ok();
}

bool Executor::set_measured(const double* p, const double* w, double gripper_m) {
  if (state_ != ExecState::kNoPose) return true;
  const Eigen::Quaterniond q = safety::quaternion_from_rotvec(w);
  if (!finite3(p) || !q.coeffs().allFinite() || !std::isfinite(gripper_m) ||
      !safety::inside_workspace(cfg_.envelope, p)) {
    return false;
  }
  p_cmd_ = Eigen::Vector3d(p[0], p[1], p[2]);
  q_cmd_ = q;
  gripper_cmd_m_ = gripper_target_m_ = gripper_m;
  last_good_p_ = p_cmd_;
  last_good_q_ = q_cmd_;
  last_good_gripper_m_ = gripper_m;
  v_cmd_.setZero();
  w_cmd_.setZero();
  state_ = ExecState::kHolding;
  return true;
}

void Executor::shutdown() {
  shut_down_ = true;
  if (state_ == ExecState::kTracking) stop(ExecEvent::kShutdown);
}

ExecEvent Executor::refuse(ExecEvent why) {
  ++stats_.refused;
  ++stats_.refused_by[static_cast<int>(why)];
  return why;
}

ExecEvent Executor::on_chunk(const msgs::ActionChunk& c, TimePoint at, char* detail, std::size_t cap) {
  char scratch[8];
  if (detail == nullptr || cap == 0) detail = scratch, cap = sizeof scratch;
  detail[0] = '\0';
  ++stats_.chunks_received;
  if (shut_down_) {
    std::snprintf(detail, cap, "shutting down");
    return refuse(ExecEvent::kShutdown);
  }
  if (!seq_reset_ && c.seq <= last_seq_) {
    std::snprintf(detail, cap, "seq %llu is not newer than %llu", static_cast<unsigned long long>(c.seq),
                  static_cast<unsigned long long>(last_seq_));
    return refuse(ExecEvent::kStale);
  }
  if (state_ == ExecState::kNoPose) {
    std::snprintf(detail, cap, "no robot state yet: nothing to start from");
    return refuse(ExecEvent::kNoMeasuredPose);
  }
  if (c.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kHold)) {
    last_seq_ = c.seq;
    seq_reset_ = false;
    last_chunk_mono_ns_ = at.mono_ns;
    ++stats_.holds_accepted;
    if (state_ == ExecState::kTracking) stop(ExecEvent::kHoldChunk);
    return ExecEvent::kNone;
  }
  if (c.kind != static_cast<std::uint8_t>(msgs::ChunkKind::kMotion) || c.horizon == 0 || c.action_dim < 7 ||
      static_cast<std::size_t>(c.horizon) * c.action_dim > msgs::kChunkActionsCapacity ||
      c.horizon >= Plan::kMaxKnots || !(c.dt_s > 0) || !std::isfinite(c.dt_s) || c.dt_s > 10 ||
      c.reference_valid == 0 || !core::plausible_stamp(c.observation_stamp_ns) || c.valid_until_ns < 0 ||
      c.valid_until_ns > core::kMaxPlausibleStampNs) {
    std::snprintf(detail, cap, "kind %u, horizon %u, action_dim %u, dt %g s, reference_valid %u, stamp %lld",
                  static_cast<unsigned>(c.kind), static_cast<unsigned>(c.horizon), static_cast<unsigned>(c.action_dim),
                  static_cast<double>(c.dt_s), static_cast<unsigned>(c.reference_valid),
                  static_cast<long long>(c.observation_stamp_ns));
    return refuse(ExecEvent::kMalformed);
  }
  const std::int64_t age_ns = at.wall_ns - c.observation_stamp_ns;
  if (age_ns < -cfg_.max_future_ns) {
    std::snprintf(detail, cap, "observation stamped %.1f ms in the future (clocks apart?)",
                  static_cast<double>(-age_ns) / 1e6);
    return refuse(ExecEvent::kFromTheFuture);
  }
  // Never trust a validity beyond the chunk's own horizon.
  const auto dt_ns = static_cast<std::int64_t>(static_cast<double>(c.dt_s) * 1e9);
  const std::int64_t horizon_end_ns = c.observation_stamp_ns + dt_ns * c.horizon;
  const std::int64_t valid_until_ns =
      c.valid_until_ns > 0 ? std::min(c.valid_until_ns, horizon_end_ns) : horizon_end_ns;
  if (at.wall_ns >= valid_until_ns) {
    std::snprintf(detail, cap, "arrived %.1f ms after its validity ended",
                  static_cast<double>(at.wall_ns - valid_until_ns) / 1e6);
    return refuse(ExecEvent::kAlreadyExpired);
  }
  const safety::ChunkView view = safety::view_of_chunk(c);
  if (safety::check_chunk(cfg_.envelope, view, detail, cap) != safety::Violation::kNone) {
    return refuse(ExecEvent::kEnvelope);
  }
  const double offset_m =
      (Eigen::Vector3d(c.reference_position_m[0], c.reference_position_m[1], c.reference_position_m[2]) - p_cmd_)
          .norm();
  if (!(offset_m <= cfg_.max_reference_offset_m)) {
    std::snprintf(detail, cap, "reference pose %.1f mm from the commanded pose (limit %.1f mm)", offset_m * 1e3,
                  cfg_.max_reference_offset_m * 1e3);
    return refuse(ExecEvent::kReferenceFar);
  }

  // Accepted: resample onto the monotonic clock, as it runs now.
  const int next = fading_ || state_ == ExecState::kTracking ? 1 - current_ : current_;
  Plan& plan = plans_[next];
  plan.seq = c.seq;
  plan.dt_ns = dt_ns;
  plan.t0_mono_ns = at.mono_ns - age_ns;
  plan.valid_until_mono_ns = at.mono_ns + (valid_until_ns - at.wall_ns);
  plan.knots = c.horizon + 1;
  const Eigen::Vector3d p_ref(c.reference_position_m[0], c.reference_position_m[1], c.reference_position_m[2]);
  const Eigen::Quaterniond q_ref = safety::quaternion_from_rotvec(c.reference_rotvec_rad);
  plan.p[0] = p_ref;
  plan.q[0] = q_ref;
  plan.gripper_m[0] = c.actions[6];
  for (int k = 0; k < c.horizon; ++k) {
    const float* a = c.actions + k * c.action_dim;
    const double w[3] = {a[3], a[4], a[5]};
    plan.p[k + 1] = p_ref + q_ref * Eigen::Vector3d(a[0], a[1], a[2]);
    plan.q[k + 1] = (q_ref * safety::quaternion_from_rotvec(w)).normalized();
    plan.gripper_m[k + 1] = a[6];
  }
  const bool was_tracking = state_ == ExecState::kTracking;
  if (cfg_.blend == BlendMode::kCrossfade) {
    // Fade from what was followed to the new chunk. From a hold, or when a fade is interrupted by yet
    // another chunk, fade from the pose last followed (the blend itself), so the desired pose never jumps.
    const bool interrupted = was_tracking && fading_;
    fade_from_hold_ = !was_tracking || interrupted;
    if (interrupted && have_last_desired_) {
      fade_hold_ = last_desired_;
    } else {
      fade_hold_.p = p_cmd_;
      fade_hold_.q = q_cmd_;
      fade_hold_.gripper_m = gripper_cmd_m_;
    }
    fading_ = true;
    fade_start_mono_ns_ = at.mono_ns;
  } else {
    fading_ = false;
  }
  current_ = next;
  if (!was_tracking) have_last_desired_ = false;
  state_ = ExecState::kTracking;
  last_seq_ = c.seq;
  seq_reset_ = false;
  last_chunk_mono_ns_ = at.mono_ns;
  ++stats_.motion_accepted;
  return ExecEvent::kNone;
}

void Executor::on_source_lost(TimePoint) {
  seq_reset_ = true;  // a restarted pointactd counts from 1 again
  if (state_ == ExecState::kTracking) stop(ExecEvent::kSourceLost);
}

void Executor::stop(ExecEvent why) {
  state_ = ExecState::kStopping;
  fading_ = false;
  last_stop_ = why;
  ++stats_.stops;
  ++stats_.stops_by[static_cast<int>(why)];
  if (why == ExecEvent::kWatchdog) seq_reset_ = true;
}

Executor::Desired Executor::sample(const Plan& plan, std::int64_t t) {
  Desired d;
  const std::int64_t rel = t - plan.t0_mono_ns;
  if (rel <= 0) {
    d.p = plan.p[0];
    d.q = plan.q[0];
    d.gripper_m = plan.gripper_m[0];
    return d;
  }
  const std::int64_t seg = rel / plan.dt_ns;
  if (seg >= plan.knots - 1) {
    d.p = plan.p[plan.knots - 1];
    d.q = plan.q[plan.knots - 1];
    d.gripper_m = plan.gripper_m[plan.knots - 1];
    return d;
  }
  const auto i = static_cast<int>(seg);
  const double u = static_cast<double>(rel - seg * plan.dt_ns) / static_cast<double>(plan.dt_ns);
  d.p = plan.p[i] + u * (plan.p[i + 1] - plan.p[i]);
  d.q = plan.q[i].slerp(u, plan.q[i + 1]);
  // The gripper command is a width to reach by step k: held, not ramped (the gripper has its own speed).
  d.gripper_m = plan.gripper_m[i + 1];
  return d;
}

Executor::Desired Executor::desired_at(std::int64_t t) const {
  const Plan& cur = plans_[current_];
  Desired d = sample(cur, t);
  if (!fading_) return d;
  const double u = static_cast<double>(t - fade_start_mono_ns_) / (cfg_.blend_window_s * 1e9);
  if (u >= 1) return d;
  Desired from;
  if (fade_from_hold_) {
    from = fade_hold_;
  } else {
    const Plan& old = plans_[1 - current_];
    // An old chunk that ran out mid-fade is faded from at its last valid instant (no jump).
    from = sample(old, std::min(t, old.valid_until_mono_ns));
  }
  const double s = smoothstep(u);
  Desired out;
  out.p = from.p + s * (d.p - from.p);
  out.q = from.q.slerp(s, d.q);
  out.gripper_m = from.gripper_m + s * (d.gripper_m - from.gripper_m);
  return out;
}

void Executor::track(const Desired& d, double dt, Setpoint* out) {
  // Feed-forward the desired motion, feed back the lag (braking-aware, so it never overshoots), then
  // cap speed and acceleration. Exact tracking when the chunk is within the limits.
  bool limited = false;
  const Desired prev = have_last_desired_ ? last_desired_ : d;
  const Eigen::Vector3d v_ff = (d.p - prev.p) / dt;
  const Eigen::Vector3d lag = prev.p - p_cmd_;
  const Eigen::Vector3d v_fb = cap_norm(lag / dt, std::sqrt(2.0 * cfg_.max_accel_mps2 * lag.norm()), &limited);
  Eigen::Vector3d v_want = cap_norm(v_ff + v_fb, cfg_.max_speed_mps, &limited);
  v_cmd_ += cap_norm(v_want - v_cmd_, cfg_.max_accel_mps2 * dt, &limited);
  p_cmd_ += v_cmd_ * dt;

  const Eigen::Vector3d w_ff = spatial_delta(prev.q, d.q) / dt;
  const Eigen::Vector3d rlag = spatial_delta(q_cmd_, prev.q);
  const Eigen::Vector3d w_fb = cap_norm(rlag / dt, std::sqrt(2.0 * cfg_.max_rot_accel_radps2 * rlag.norm()), &limited);
  const Eigen::Vector3d w_want = cap_norm(w_ff + w_fb, cfg_.max_rot_speed_radps, &limited);
  w_cmd_ += cap_norm(w_want - w_cmd_, cfg_.max_rot_accel_radps2 * dt, &limited);
  q_cmd_ = (exp_rotvec(w_cmd_ * dt) * q_cmd_).normalized();

  gripper_target_m_ = std::clamp(d.gripper_m, cfg_.envelope.gripper_min_m, cfg_.envelope.gripper_max_m);
  last_desired_ = d;
  have_last_desired_ = true;
  out->limited = limited;
}

void Executor::decelerate(double dt) {
  const double v = v_cmd_.norm(), w = w_cmd_.norm();
  const double dv = cfg_.max_accel_mps2 * dt, dw = cfg_.max_rot_accel_radps2 * dt;
  v_cmd_ = v <= dv ? Eigen::Vector3d::Zero() : Eigen::Vector3d(v_cmd_ * ((v - dv) / v));
  w_cmd_ = w <= dw ? Eigen::Vector3d::Zero() : Eigen::Vector3d(w_cmd_ * ((w - dw) / w));
  const Eigen::Vector3d p_next = p_cmd_ + v_cmd_ * dt;
  const double pn[3] = {p_next.x(), p_next.y(), p_next.z()};
  if (safety::inside_workspace(cfg_.envelope, pn)) {
    p_cmd_ = p_next;
  } else {
    v_cmd_.setZero();  // the box wins over the deceleration limit
  }
  q_cmd_ = (exp_rotvec(w_cmd_ * dt) * q_cmd_).normalized();
  gripper_target_m_ = gripper_cmd_m_;  // the gripper stays where it is
  if (v_cmd_.isZero() && w_cmd_.isZero()) state_ = ExecState::kHolding;
}

bool Executor::next(TimePoint at, Setpoint* out) {
  if (state_ == ExecState::kNoPose) return false;
  const std::int64_t t = at.mono_ns;
  // No time elapsed (a repeated or backwards call): the same command again, nothing integrated.
  const bool first = last_mono_ns_ == 0;
  const bool elapsed = first || t > last_mono_ns_;
  const double dt = std::min(first ? 1.0 / cfg_.rate_hz : static_cast<double>(t - last_mono_ns_) / 1e9,
                             0.1);  // a stalled caller must not integrate one huge step
  if (elapsed) last_mono_ns_ = t;
  out->limited = false;
  // No chunk for a watchdog period, whatever the state: the writer may have restarted, from seq 1.
  if (last_chunk_mono_ns_ != 0 && t - last_chunk_mono_ns_ > cfg_.watchdog_ns) seq_reset_ = true;
  if (state_ == ExecState::kTracking) {
    if (t - last_chunk_mono_ns_ > cfg_.watchdog_ns) {
      stop(ExecEvent::kWatchdog);
    } else if (t >= plans_[current_].valid_until_mono_ns) {
      stop(ExecEvent::kChunkExpired);
    }
  }
  if (!elapsed) {
    // keep the command as it is
  } else if (state_ == ExecState::kTracking) {
    track(desired_at(t), dt, out);
    if (fading_ && static_cast<double>(t - fade_start_mono_ns_) >= cfg_.blend_window_s * 1e9) fading_ = false;
  } else if (state_ == ExecState::kStopping) {
    decelerate(dt);
  } else {
    v_cmd_.setZero();
    w_cmd_.setZero();
  }
  if (elapsed) {
    const double g_step = cfg_.gripper_speed_mps * dt;
    gripper_cmd_m_ += std::clamp(gripper_target_m_ - gripper_cmd_m_, -g_step, g_step);
  }

  const double p[3] = {p_cmd_.x(), p_cmd_.y(), p_cmd_.z()};
  // The last guard: a setpoint is finite and inside the box, or the executor holds where it was.
  if (!safety::inside_workspace(cfg_.envelope, p) || !q_cmd_.coeffs().allFinite() || !std::isfinite(gripper_cmd_m_)) {
    if (state_ == ExecState::kTracking || state_ == ExecState::kStopping) stop(ExecEvent::kEnvelope);
    state_ = ExecState::kHolding;
    v_cmd_.setZero();
    w_cmd_.setZero();
    p_cmd_ = last_good_p_;
    q_cmd_ = last_good_q_;
    gripper_cmd_m_ = gripper_target_m_ = last_good_gripper_m_;
  } else {
    last_good_p_ = p_cmd_;
    last_good_q_ = q_cmd_;
    last_good_gripper_m_ = gripper_cmd_m_;
  }
  for (int i = 0; i < 3; ++i) out->p_base_m[i] = p_cmd_[i];
  out->q_base_xyzw[0] = q_cmd_.x();
  out->q_base_xyzw[1] = q_cmd_.y();
  out->q_base_xyzw[2] = q_cmd_.z();
  out->q_base_xyzw[3] = q_cmd_.w();
  out->gripper_width_m = gripper_cmd_m_;
  out->wall_ns = at.wall_ns;
  out->state = state_;
  out->chunk_seq = state_ == ExecState::kTracking ? plans_[current_].seq : 0;
  ++stats_.setpoints;
  if (out->limited) ++stats_.limited_setpoints;
  return true;
}

}  // namespace pointact::arm
