#include <algorithm>
#include <cstring>

#include "pointact/msgs/msgs.h"

namespace pointact::msgs {

const char* reason_name(int bit) {
  static constexpr const char* kNames[kNumReasons] = {
      "state_missing",       "state_stale",           "state_invalid",
      "features_missing",    "features_stale",        "features_invalid",
      "instruction_missing", "grounding_missing",     "grounding_other_episode",
      "grounding_malformed", "grounding_outside_image", "grounding_no_depth",
      "grounding_no_frame",  "depth_stale",           "robot_fault",
      "head_failed",         "overrun",               "features_other_episode"};
  return bit >= 0 && bit < kNumReasons ? kNames[bit] : "unknown";
}

std::uint32_t set_text(std::uint8_t* field, std::size_t capacity, const char* text) {
  const std::size_t n = std::min(std::strlen(text), capacity);
  std::memcpy(field, text, n);
  if (n < capacity) std::memset(field + n, 0, capacity - n);
  return static_cast<std::uint32_t>(n);
}

}  // namespace pointact::msgs
