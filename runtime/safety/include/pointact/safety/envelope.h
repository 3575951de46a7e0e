// The output envelope of an action chunk, enforced below the policy (as libfranka enforces its limits
// below the controller): every absolute step target T_ref · T_rel_k inside a workspace box in the base
// frame, bounded translation and rotation per step and per second, gripper commands in range, every
// number finite. pointactd checks it before publishing; the arm-side executor checks it again on receipt.
#pragma once

#include <cstddef>

#include "pointact/core/status.h"

namespace pointact::safety {

struct Envelope {
  double workspace_min_m[3] = {0.10, -0.60, 0.00};  ///< base frame, per axis
  double workspace_max_m[3] = {0.90, 0.60, 0.90};
  double max_step_translation_m = 0.05;  ///< between consecutive steps (step 0: from the reference pose)
  double max_step_rotation_rad = 0.35;
  double max_speed_mps = 0.5;  ///< the same divided by the chunk's dt_s
  double max_rot_speed_radps = 3.5;
  double gripper_min_m = 0.0, gripper_max_m = 0.08;  ///< the absolute gripper width command (action 6)
};

/// A chunk as both sides hold it (pointactd's plain struct, the arm's DDS sample).
struct ChunkView {
  const double* reference_position_m = nullptr;  ///< [3], base frame
  const double* reference_rotvec_rad = nullptr;  ///< [3]
  int horizon = 0, action_dim = 0;
  double dt_s = 0;
  const float* actions = nullptr;  ///< [horizon][action_dim]: dx dy dz rx ry rz gripper …
};

/// The view of any chunk type with the ActionChunk field names (pointactd's and the DDS sample).
template <class Chunk>
ChunkView view_of_chunk(const Chunk& c) {
  ChunkView v;
  v.reference_position_m = c.reference_position_m;
  v.reference_rotvec_rad = c.reference_rotvec_rad;
  v.horizon = c.horizon;
  v.action_dim = c.action_dim;
  v.dt_s = c.dt_s;
  v.actions = c.actions;
  return v;
}

enum class Violation { kNone, kNonFinite, kOutsideWorkspace, kStepLimit, kGripperRange };

/// Every limit finite, positive where it bounds motion, and min < max.
Status validate_envelope(const Envelope& e);
/// True when p_m is inside the workspace box.
bool inside_workspace(const Envelope& e, const double* p_m);
/// The first violation of `e` by the chunk's steps (kNone: inside), described in `detail`: finiteness of
/// the reference pose, dt and actions first, then per step the workspace, the step and speed limits and
/// the gripper range. Allocation-free.
Violation check_chunk(const Envelope& e, const ChunkView& c, char* detail, std::size_t detail_capacity);

}  // namespace pointact::safety
