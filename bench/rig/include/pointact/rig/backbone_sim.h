// Stand-in for the VLA backbone (System 2): VL token features of a configurable count and width,
// deterministic per instruction text, with the image/text token masks GR00T uses.
#pragma once

#include <cstdint>
#include <string>

#include "pointact/msgs/msgs.h"

namespace pointact::rig {

struct BackboneConfig {
  int tokens = 32;
  int width = 48;         ///< must equal the model's VL width
  int image_tokens = 20;  ///< the first tokens are image tokens, the rest text
};

/// Fills `out` (f32 data) for `instruction`; the same text always gives the same features.
void make_vl_features(const BackboneConfig& config, const std::string& instruction, std::uint64_t episode_id,
                      std::int64_t stamp_ns, msgs::VlFeatures* out);

}  // namespace pointact::rig
