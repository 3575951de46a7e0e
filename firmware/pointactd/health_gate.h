// The health gate of an update (pointact-flash push, README "Flashing"): waits on DDS for the
// running pointactd's Health to be acceptable for a while, so a release that starts but never runs
// properly is rolled back. It runs on the robot, with the config's own DDS settings.
#pragma once

#include <cstdint>
#include <string>

#include "pointact/core/status.h"
#include "pointact/node/node_config.h"

namespace pointact::firmware {

struct HealthGate {
  double timeout_s = 30;              ///< give up after this long
  double healthy_for_s = 3;           ///< acceptable Health continuously for this long (ticks advancing)
  std::uint32_t allowed_reasons = 0;  ///< Health.reasons bits tolerated (an idle robot: instruction_missing, …)
};

/// "instruction_missing,grounding_missing" (or "none", "") into a reason mask; an unknown name is an
/// error listing the known ones.
Status parse_reason_list(const std::string& text, std::uint32_t* mask);

/// Whether one Health sample passes: state ok, or not fault and every reason allowed.
bool health_acceptable(std::uint8_t state, std::uint32_t reasons, std::uint32_t allowed_reasons);

/// Prints progress on stdout; returns 0 when the gate passed, 1 with the reason on stderr.
int wait_healthy(const node::NodeConfig& cfg, const HealthGate& gate);

}  // namespace pointact::firmware
