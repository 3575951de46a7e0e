// Deterministic inputs for one head call, the same for pointact and the PyTorch peer (pointact-bench
// writes them, bench/peer reads them): GR00T's state, VL features and masks, start noise, displacement;
// π0.5's prefix K/V (bf16, as openpi's cache holds them) with its validity, start noise, displacement.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pointact/models/gr00t_head.h"
#include "pointact/models/pi05_head.h"

namespace pointact::bench {

struct HeadInputs {
  std::vector<float> state, vl, noise;
  std::vector<std::uint8_t> image_mask, attention_mask;
  float displacement_m[3] = {0.12f, -0.05f, 0.21f};
  int num_vl = 0;
  models::Gr00tHeadInputs view(std::uint64_t vl_sample_id) const;
};

/// `num_vl` tokens: the first 5/8 image tokens (GR00T puts the image first), the rest text, all attended.
HeadInputs make_head_inputs(const models::Gr00tHeadDims& d, int num_vl, std::uint64_t seed);
/// Writes them as the tensors reference_head.py and pointact-convert read ("" on success).
std::string save_head_inputs(const std::string& path, const HeadInputs& in, const models::Gr00tHeadDims& d);

struct Pi05Inputs {
  std::vector<std::uint16_t> k, v;  ///< [layers][tokens][kv_width] bf16
  std::vector<std::uint8_t> valid;
  std::vector<float> noise;
  float displacement_m[3] = {0.12f, -0.05f, 0.21f};
  models::Pi05HeadInputs view(std::uint64_t sample_id) const;
};

/// `tokens` prefix rows per layer, the last 1/16 padding (not attended), values ~N(0, 1) in bf16.
Pi05Inputs make_pi05_inputs(const models::Pi05HeadDims& d, int tokens, std::uint64_t seed);
/// Writes them as the tensors reference_pi05.py and pointact-convert read ("" on success).
std::string save_pi05_inputs(const std::string& path, const Pi05Inputs& in, const models::Pi05HeadDims& d);

}  // namespace pointact::bench
