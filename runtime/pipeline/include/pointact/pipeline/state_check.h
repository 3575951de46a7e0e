// The robot state as pointactd trusts it: the E-stop and fault flags first, then a plausible stamp,
// finite numbers, a TCP near the workspace and fingers no wider than the gripper, then its age. One
// function, so the pipeline and the fuzz target check the same thing. Never allocates.
#pragma once

#include <cstdint>

#include "pointact/pipeline/tick_types.h"
#include "pointact/safety/envelope.h"

namespace pointact::pipeline {

/// How far outside the workspace box a measured TCP may be before the state is implausible: the arm
/// can start a little outside (a home pose), never metres away.
inline constexpr double kStateWorkspaceMarginM = 0.25;
/// Per-finger widths (each half the opening) may read slightly negative or wide from encoder noise.
inline constexpr double kFingerWidthSlackM = 0.02;

struct StateVerdict {
  Reason reason = Reason::kStateMissing;  ///< meaningless when ok
  bool ok = false;
  char detail[kDetailCapacity] = {};
};

/// `s` at time `now_ns` against `max_age_ns` and `envelope`: ok, or robot_fault, state_invalid or
/// state_stale with the detail to report.
StateVerdict validate_robot_state(const RobotState& s, std::int64_t now_ns, std::int64_t max_age_ns,
                                  const safety::Envelope& envelope);

}  // namespace pointact::pipeline
