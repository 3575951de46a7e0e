// The smoothness figure of the arm-side executor's blending: a recorded stream of action chunks (as
// they arrived, with their arrival times) is replayed offline through the executor at its rate, with
// and without crossfading, and the peak setpoint acceleration right after each chunk boundary is taken.
#pragma once

#include <cstdint>
#include <vector>

#include "pointact/arm/executor.h"
#include "pointact/msgs/msgs.h"

namespace pointact::rig {

struct RecordedChunk {
  msgs::ActionChunk chunk;
  arm::TimePoint at;  ///< when it arrived
};

struct BoundaryAccel {
  double peak_mps2 = 0;       ///< the highest setpoint acceleration within window_s after any boundary
  double mean_peak_mps2 = 0;  ///< the mean over boundaries of each one's peak
  int boundaries = 0;         ///< accepted motion chunks that replaced another
  std::uint64_t limited = 0;  ///< setpoints the executor's limits shaped
};

/// Replays `chunks` (arrival order) from the arm's pose (p0, rotvec w0, gripper g0) through an executor
/// with `config`, at its rate, until the last chunk's validity ends.
BoundaryAccel replay_boundary_accel(const arm::ExecutorConfig& config, const double* p0_m, const double* w0_rad,
                                    double g0_m, const std::vector<RecordedChunk>& chunks, double window_s = 0.1);

}  // namespace pointact::rig
