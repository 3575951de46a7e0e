// Stand-in for the VLA backbone (System 2): GR00T's VL token features of a configurable count and width,
// with the image/text token masks GR00T uses, or π0.5's per-layer prefix KV cache; both deterministic per
// instruction text.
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

/// π0.5's prefix: `tokens` rows per layer (the last `padding` not attended), K and V of `kv_width`.
struct PrefixConfig {
  int layers = 3;
  int tokens = 24;
  int padding = 4;
  int kv_width = 16;  ///< must equal the model's kv_heads × head_dim
};

/// Fills `out` with layer `layer` of the prefix for `instruction` (bf16, values ~N(0, 0.5)); the same text
/// and layer always give the same K/V.
void make_prefix_kv_layer(const PrefixConfig& config, const std::string& instruction, std::uint64_t episode_id,
                          std::uint64_t observation_id, int layer, std::int64_t stamp_ns, msgs::PrefixKv* out);

}  // namespace pointact::rig
