// The arm-side executor's settings (every key documented in firmware/pointact-arm/pointact-arm.yaml):
// the setpoint rate, how consecutive chunks are blended, the envelope and the velocity and acceleration
// limits enforced on the setpoints, and the watchdog. Bad values are errors at start-up.
#pragma once

#include <cstdint>
#include <string>

#include "pointact/core/status.h"
#include "pointact/safety/envelope.h"

namespace pointact::arm {

enum class BlendMode {
  kNone,       ///< a new chunk takes over at once
  kCrossfade,  ///< the new chunk fades in over blend_window_s (smoothstep weight, SE(3) interpolation)
};

struct ExecutorConfig {
  double rate_hz = 500;  ///< setpoints per second (30–1000)
  BlendMode blend = BlendMode::kCrossfade;
  double blend_window_s = 0.08;  ///< below pointactd's chunk period, so one fade ends before the next
  /// No chunk (motion or hold) for this long: decelerate to a hold. Also the DDS deadline requested on
  /// action_chunk (pointactd must offer a shorter one).
  std::int64_t watchdog_ns = 300'000'000;
  /// A chunk stamped further in the future than this (the producer's clock ahead of ours) is refused.
  std::int64_t max_future_ns = 50'000'000;
  /// A chunk whose reference pose is further than this from the pose the executor commands is refused
  /// (a stale or foreign chunk would otherwise send the arm to targets computed for another pose).
  double max_reference_offset_m = 0.1;
  /// Chunk steps are checked against this on receipt (pointactd checks the same before publishing).
  safety::Envelope envelope;
  double max_speed_mps = 0.5;          ///< setpoint translation speed
  double max_accel_mps2 = 5.0;         ///< setpoint translation acceleration (also the stop deceleration)
  double max_rot_speed_radps = 3.0;    ///< setpoint angular speed
  double max_rot_accel_radps2 = 30.0;  ///< setpoint angular acceleration (also the stop deceleration)
  double gripper_speed_mps = 0.1;      ///< gripper width rate
};

/// Every value in range (rate 30–1000 Hz, positive limits, blend window below the watchdog, …).
Status validate_executor_config(const ExecutorConfig& c);

/// The longest a stop can take from full speed: the bound the watchdog's "decelerate to a hold" meets.
double max_stop_time_s(const ExecutorConfig& c);

}  // namespace pointact::arm
