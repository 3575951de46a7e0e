#include "pointact/pipeline/state_check.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "pointact/core/clock.h"
#include "pointact/core/finite.h"

namespace pointact::pipeline {
namespace {

StateVerdict refuse(Reason reason, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
StateVerdict refuse(Reason reason, const char* fmt, ...) {
  StateVerdict v;
  v.reason = reason;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(v.detail, sizeof v.detail, fmt, ap);
  va_end(ap);
  return v;
}

}  // namespace

StateVerdict validate_robot_state(const RobotState& s, std::int64_t now_ns, std::int64_t max_age_ns,
                                  const safety::Envelope& env) {
  // The flags first: a state whose pose is unusable must still stop the arm if it reports an E-stop.
  if (s.estop || s.fault)
    return refuse(Reason::kRobotFault, "the arm reports %s", s.estop ? "an emergency stop" : "a fault");
  if (!core::plausible_stamp(s.stamp_ns)) {
    return refuse(Reason::kStateInvalid, "robot state stamp %lld ns is not a time", static_cast<long long>(s.stamp_ns));
  }
  if (!core::all_finite(s.tcp_position_m, 3) || !core::all_finite(s.tcp_rotvec_rad, 3) ||
      !core::all_finite(s.finger_width_m, 2)) {
    return refuse(Reason::kStateInvalid, "robot state holds a NaN or infinity (TCP pose or finger widths)");
  }
  // Finite is not plausible: a TCP far outside the workspace box, or fingers wider than any gripper, is
  // a broken or spoofed state, and it would become the reference pose of every action in the chunk.
  for (int i = 0; i < 3; ++i) {
    const double p = s.tcp_position_m[i];
    if (p < env.workspace_min_m[i] - kStateWorkspaceMarginM || p > env.workspace_max_m[i] + kStateWorkspaceMarginM) {
      return refuse(Reason::kStateInvalid,
                    "robot state TCP (%.3f, %.3f, %.3f) m is more than %.2f m outside the workspace box: implausible",
                    s.tcp_position_m[0], s.tcp_position_m[1], s.tcp_position_m[2], kStateWorkspaceMarginM);
    }
  }
  for (double w : s.finger_width_m) {
    if (w < -kFingerWidthSlackM || w > env.gripper_max_m + kFingerWidthSlackM) {
      return refuse(Reason::kStateInvalid, "robot state finger width %.4f m is outside [0, %.3f] m: implausible", w,
                    env.gripper_max_m);
    }
  }
  const std::int64_t age = now_ns - s.stamp_ns;  // both plausible: no overflow
  if (!(age <= max_age_ns && age >= -max_age_ns)) {
    return refuse(Reason::kStateStale, "robot state is %.1f ms old (limit %.1f ms)", static_cast<double>(age) / 1e6,
                  static_cast<double>(max_age_ns) / 1e6);
  }
  StateVerdict ok;
  ok.ok = true;
  return ok;
}

}  // namespace pointact::pipeline
