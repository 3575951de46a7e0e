// Deterministic inputs for one head call (state, VL features and masks, start noise, displacement), the
// same for pointact and the PyTorch peer: pointact-bench writes them, bench/peer reads them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pointact/models/gr00t_head.h"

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

}  // namespace pointact::bench
