// VL features as the head consumes them: fp32, checked against the model's width and the capacity.
// The conversion (bf16/f16 → fp32, finiteness) runs on the DDS ingest thread, so the control thread
// gets a ready frame through the triple buffer (DESIGN.md §3).
#pragma once

#include <cstdint>
#include <vector>

#include "pointact/pipeline/tick_types.h"

namespace pointact::pipeline {

struct VlFeaturesFrame {
  bool valid = false;
  char problem[128] = {};  ///< why !valid
  std::int64_t stamp_ns = 0;
  std::uint64_t episode_id = 0;
  std::uint64_t sample_id = 0;  ///< increases per received sample (the head's K/V cache key)
  int num_tokens = 0, width = 0;
  std::uint8_t image_mask[kMaxVlTokens] = {};
  std::uint8_t attention_mask[kMaxVlTokens] = {};
  std::vector<float> data;  ///< sized once: max_tokens × width
};

/// Sizes `frame` for up to `max_tokens` tokens of `width` (start-up only: allocates).
void reserve_vl_frame(int max_tokens, int width, VlFeaturesFrame* frame);
/// Converts and checks `msg` into `frame` (reserved). Sets valid/problem; never allocates.
void convert_vl_features(const VlFeaturesView& msg, int width, int max_tokens, std::uint64_t sample_id,
                         VlFeaturesFrame* frame);

}  // namespace pointact::pipeline
