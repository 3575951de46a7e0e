#include "pointact/arm/executor_config.h"

#include <algorithm>
#include <cmath>

namespace pointact::arm {

Status validate_executor_config(const ExecutorConfig& c) {
  if (!std::isfinite(c.rate_hz) || c.rate_hz < 30 || c.rate_hz > 1000) {
    return Status::error(StatusCode::kInvalidArgument, "executor: rate_hz %g outside [30, 1000]", c.rate_hz);
  }
  const struct {
    const char* name;
    double v;
  } positive[] = {{"max_speed_mps", c.max_speed_mps},
                  {"max_accel_mps2", c.max_accel_mps2},
                  {"max_rot_speed_radps", c.max_rot_speed_radps},
                  {"max_rot_accel_radps2", c.max_rot_accel_radps2},
                  {"gripper_speed_mps", c.gripper_speed_mps},
                  {"max_reference_offset_m", c.max_reference_offset_m}};
  for (const auto& p : positive) {
    if (!std::isfinite(p.v) || !(p.v > 0)) {
      return Status::error(StatusCode::kInvalidArgument, "executor: %s = %g must be a finite number > 0", p.name, p.v);
    }
  }
  if (c.watchdog_ns < 10'000'000 || c.watchdog_ns > 10'000'000'000) {
    return Status::error(StatusCode::kInvalidArgument, "executor: watchdog_ms %.1f outside [10, 10000]",
                         static_cast<double>(c.watchdog_ns) / 1e6);
  }
  if (c.max_future_ns < 0 || c.max_future_ns > 1'000'000'000) {
    return Status::error(StatusCode::kInvalidArgument, "executor: max_future_ms %.1f outside [0, 1000]",
                         static_cast<double>(c.max_future_ns) / 1e6);
  }
  if (c.blend == BlendMode::kCrossfade && (!std::isfinite(c.blend_window_s) || c.blend_window_s <= 0 ||
                                           c.blend_window_s * 1e9 >= static_cast<double>(c.watchdog_ns))) {
    return Status::error(StatusCode::kInvalidArgument,
                         "executor: blend_window_s %g must be > 0 and shorter than the watchdog (%.0f ms)",
                         c.blend_window_s, static_cast<double>(c.watchdog_ns) / 1e6);
  }
  return safety::validate_envelope(c.envelope);
}

double max_stop_time_s(const ExecutorConfig& c) {
  return std::max(c.max_speed_mps / c.max_accel_mps2, c.max_rot_speed_radps / c.max_rot_accel_radps2) + 1.0 / c.rate_hz;
}

}  // namespace pointact::arm
