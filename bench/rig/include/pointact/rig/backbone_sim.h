// Stand-in for the VLA backbone (System 2). For GR00T: VL tokens that carry the image and the words, as
// a VLM's do — one token per patch of the rendered colour frame (a fixed, seeded random projection of
// the patch's downsampled colours, plus a per-patch position embedding) then one fixed embedding per
// word of the instruction — with Eagle-style image/text masks. For π0.5: the per-layer prefix KV cache.
// Deterministic; the collector (training data) and the closed loop (DDS) call the same function.
#pragma once

#include <cstdint>
#include <string>

#include "pointact/msgs/msgs.h"

namespace pointact::rig {

struct BackboneConfig {
  int width = 48;                              ///< must equal the model's VL width
  int grid_cols = 8, grid_rows = 6;            ///< image tokens = cols × rows patches of the frame
  int max_text_tokens = 16;                    ///< words past this are dropped
  std::uint64_t seed = 0x9e3779b97f4a7c15ull;  ///< the projection, position and word embeddings
};

inline constexpr int kPatchCells = 4;  ///< each patch is averaged over kPatchCells × kPatchCells cells
inline constexpr int kPatchValues = kPatchCells * kPatchCells * 3;

/// Tokens for this instruction: image tokens + its words (capped).
int vl_token_count(const BackboneConfig& config, const std::string& instruction);

/// The words a text token is made of: lower-cased runs of letters and digits.
int count_words(const std::string& instruction);

/// Computes the VL tokens of `rgb` (RGB8, width × height, top row first) and `instruction` into
/// `tokens` (vl_token_count × width floats), `image_mask` and `attention_mask` (vl_token_count bytes):
/// image tokens first (image_mask 1), then text (image_mask 0); every token attended. Returns the count.
int compute_vl_tokens(const BackboneConfig& config, const std::uint8_t* rgb, int width, int height,
                      const std::string& instruction, float* tokens, std::uint8_t* image_mask,
                      std::uint8_t* attention_mask);

/// The same as a VlFeatures sample (f32 data). False (and `out` untouched) if the tokens do not fit
/// the message or the frame is empty.
bool make_vl_features(const BackboneConfig& config, const std::uint8_t* rgb, int width, int height,
                      const std::string& instruction, std::uint64_t episode_id, std::int64_t stamp_ns,
                      msgs::VlFeatures* out);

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
