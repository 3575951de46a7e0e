#include "pointact/pipeline/tick_types.h"

#include <cstdio>

namespace pointact::pipeline {

const char* reason_name(int index) {
  static constexpr const char* kNames[kNumReasons] = {"state_missing",
                                                      "state_stale",
                                                      "state_invalid",
                                                      "features_missing",
                                                      "features_stale",
                                                      "features_invalid",
                                                      "instruction_missing",
                                                      "grounding_missing",
                                                      "grounding_other_episode",
                                                      "grounding_malformed",
                                                      "grounding_outside_image",
                                                      "grounding_no_depth",
                                                      "grounding_no_frame",
                                                      "depth_stale",
                                                      "robot_fault",
                                                      "head_failed",
                                                      "overrun",
                                                      "features_other_episode",
                                                      "grounding_stale",
                                                      "outside_workspace",
                                                      "step_limit",
                                                      "gripper_range",
                                                      "output_invalid"};
  return index >= 0 && index < kNumReasons ? kNames[index] : "unknown";
}

void reasons_to_text(ReasonSet reasons, char* out, std::size_t capacity) {
  std::size_t used = 0;
  out[0] = '\0';
  for (int b = 0; b < kNumReasons; ++b) {
    if ((reasons & (1u << b)) == 0) continue;
    const int n = std::snprintf(out + used, capacity - used, "%s%s", used == 0 ? "" : ",", reason_name(b));
    if (n < 0 || used + static_cast<std::size_t>(n) >= capacity) {
      out[used] = '\0';  // a name cut in half would read as another reason
      break;
    }
    used += static_cast<std::size_t>(n);
  }
}

}  // namespace pointact::pipeline
