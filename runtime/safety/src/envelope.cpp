#include "pointact/safety/envelope.h"

#include <cmath>
#include <cstdio>

#include "pointact/core/finite.h"
#include "pointact/safety/rotation.h"

namespace pointact::safety {

namespace {}  // namespace

Status validate_envelope(const Envelope& e) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(e.workspace_min_m[i]) || !std::isfinite(e.workspace_max_m[i]) ||
        !(e.workspace_min_m[i] < e.workspace_max_m[i])) {
      return Status::error(StatusCode::kInvalidArgument,
                           "safety: workspace %c range [%g, %g] m must be finite with min < max", "xyz"[i],
                           e.workspace_min_m[i], e.workspace_max_m[i]);
    }
  }
  const struct {
    const char* name;
    double v;
  } positive[] = {{"max_step_translation_m", e.max_step_translation_m},
                  {"max_step_rotation_rad", e.max_step_rotation_rad},
                  {"max_speed_mps", e.max_speed_mps},
                  {"max_rot_speed_radps", e.max_rot_speed_radps}};
  for (const auto& p : positive) {
    if (!std::isfinite(p.v) || !(p.v > 0)) {
      return Status::error(StatusCode::kInvalidArgument, "safety: %s = %g must be a finite number > 0", p.name, p.v);
    }
  }
  if (!std::isfinite(e.gripper_min_m) || !std::isfinite(e.gripper_max_m) || !(e.gripper_min_m < e.gripper_max_m)) {
    return Status::error(StatusCode::kInvalidArgument,
                         "safety: gripper range [%g, %g] m must be finite with gripper_min_m < gripper_max_m",
                         e.gripper_min_m, e.gripper_max_m);
  }
  return Status::ok();
}

bool inside_workspace(const Envelope& e, const double* p) {
  for (int i = 0; i < 3; ++i) {
    if (!(p[i] >= e.workspace_min_m[i] && p[i] <= e.workspace_max_m[i])) return false;  // NaN is outside
  }
  return true;
}

Violation check_chunk(const Envelope& e, const ChunkView& c, char* detail, std::size_t cap) {
  if (!core::all_finite(c.reference_position_m, 3) || !core::all_finite(c.reference_rotvec_rad, 3) ||
      !std::isfinite(c.dt_s)) {
    std::snprintf(detail, cap, "the chunk's reference pose or dt holds a NaN or infinity");
    return Violation::kNonFinite;
  }
  for (int i = 0; i < c.horizon * c.action_dim; ++i) {
    if (!std::isfinite(c.actions[i])) {
      std::snprintf(detail, cap, "action %d of step %d is %g", i % c.action_dim, i / c.action_dim,
                    static_cast<double>(c.actions[i]));
      return Violation::kNonFinite;
    }
  }
  if (!(c.dt_s > 0) || c.action_dim < 7) {
    std::snprintf(detail, cap, "a chunk with dt_s %g and action_dim %d cannot be checked", c.dt_s, c.action_dim);
    return Violation::kNonFinite;
  }
  const Eigen::Vector3d p_ref(c.reference_position_m[0], c.reference_position_m[1], c.reference_position_m[2]);
  const Eigen::Quaterniond q_ref = quaternion_from_rotvec(c.reference_rotvec_rad);
  Eigen::Vector3d p_prev = p_ref;
  Eigen::Quaterniond q_prev = q_ref;
  for (int k = 0; k < c.horizon; ++k) {
    const float* a = c.actions + k * c.action_dim;
    // T_abs_k = T_ref · T_rel_k (method.md §3).
    const Eigen::Vector3d p = p_ref + q_ref * Eigen::Vector3d(a[0], a[1], a[2]);
    const double w[3] = {a[3], a[4], a[5]};
    const Eigen::Quaterniond q = q_ref * quaternion_from_rotvec(w);
    const double pk[3] = {p.x(), p.y(), p.z()};
    if (!inside_workspace(e, pk)) {
      std::snprintf(detail, cap,
                    "step %d target (%.3f, %.3f, %.3f) m is outside the workspace [%.2f..%.2f, %.2f..%.2f, "
                    "%.2f..%.2f]",
                    k, p.x(), p.y(), p.z(), e.workspace_min_m[0], e.workspace_max_m[0], e.workspace_min_m[1],
                    e.workspace_max_m[1], e.workspace_min_m[2], e.workspace_max_m[2]);
      return Violation::kOutsideWorkspace;
    }
    const double step_m = (p - p_prev).norm();
    if (!(step_m <= e.max_step_translation_m) || !(step_m / c.dt_s <= e.max_speed_mps)) {
      std::snprintf(detail, cap, "step %d moves %.1f mm in %.0f ms (%.2f m/s; limits %.1f mm per step, %.2f m/s)", k,
                    step_m * 1e3, c.dt_s * 1e3, step_m / c.dt_s, e.max_step_translation_m * 1e3, e.max_speed_mps);
      return Violation::kStepLimit;
    }
    const double step_rad = angle_between(q_prev, q);
    if (!(step_rad <= e.max_step_rotation_rad) || !(step_rad / c.dt_s <= e.max_rot_speed_radps)) {
      std::snprintf(detail, cap, "step %d turns %.3f rad in %.0f ms (%.2f rad/s; limits %.3f rad per step, %.2f rad/s)",
                    k, step_rad, c.dt_s * 1e3, step_rad / c.dt_s, e.max_step_rotation_rad, e.max_rot_speed_radps);
      return Violation::kStepLimit;
    }
    const double g = a[6];
    if (!(g >= e.gripper_min_m && g <= e.gripper_max_m)) {
      std::snprintf(detail, cap, "step %d gripper command %.4f m is outside [%.4f, %.4f] m", k, g, e.gripper_min_m,
                    e.gripper_max_m);
      return Violation::kGripperRange;
    }
    p_prev = p;
    q_prev = q;
  }
  return Violation::kNone;
}

}  // namespace pointact::safety
