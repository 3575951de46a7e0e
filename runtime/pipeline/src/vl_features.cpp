#include "pointact/pipeline/vl_features.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "pointact/core/clock.h"
#include "pointact/kernels/ops.h"

namespace pointact::pipeline {

void reserve_vl_frame(int max_tokens, int width, VlFeaturesFrame* frame) {
  frame->data.assign(static_cast<std::size_t>(max_tokens) * width, 0.0f);
}

void convert_vl_features(const VlFeaturesView& msg, int width, int max_tokens, std::uint64_t sample_id,
                         VlFeaturesFrame* f) {
  f->valid = false;
  f->problem[0] = '\0';
  f->stamp_ns = msg.stamp_ns;
  f->episode_id = msg.episode_id;
  f->sample_id = sample_id;
  f->num_tokens = static_cast<int>(msg.num_tokens);
  f->width = static_cast<int>(msg.width);
  const int cap = std::min<int>({max_tokens, kMaxVlTokens, static_cast<int>(msg.mask_capacity)});
  if (!core::plausible_stamp(msg.stamp_ns)) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features stamp %lld ns is not a time",
                  static_cast<long long>(msg.stamp_ns));
    f->stamp_ns = 0;  // ages are never computed from it
    return;
  }
  if (static_cast<int>(msg.width) != width) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features width %u, the model's VL width is %d", msg.width, width);
    return;
  }
  if (msg.num_tokens == 0 || static_cast<int>(msg.num_tokens) > cap) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features has %u tokens, expected 1..%d", msg.num_tokens, cap);
    return;
  }
  std::size_t elem = 0;
  switch (static_cast<VlDtype>(msg.dtype)) {
    case VlDtype::kF32:
      elem = 4;
      break;
    case VlDtype::kBf16:
    case VlDtype::kF16:
      elem = 2;
      break;
    default:
      std::snprintf(f->problem, sizeof f->problem, "vl_features dtype %u is not f32/bf16/f16", msg.dtype);
      return;
  }
  if (msg.stamp_ns <= 0) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features stamp_ns %lld is not a time",
                  static_cast<long long>(msg.stamp_ns));
    return;
  }
  const std::size_t n = static_cast<std::size_t>(msg.num_tokens) * msg.width;
  if (n * elem > msg.data_capacity) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features %u tokens x %u x %zu B exceed the %zu-byte sample",
                  msg.num_tokens, msg.width, elem, msg.data_capacity);
    return;
  }
  if (msg.data_length != n * elem) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features data_length %u, expected %zu (%u tokens x %u x %zu B)",
                  msg.data_length, n * elem, msg.num_tokens, msg.width, elem);
    return;
  }
  float* dst = f->data.data();
  if (elem == 4) {
    std::memcpy(dst, msg.data, n * 4);
  } else {
    std::uint16_t tmp[1024];
    for (std::size_t i = 0; i < n; i += 1024) {
      const std::size_t m = std::min<std::size_t>(1024, n - i);
      std::memcpy(tmp, msg.data + 2 * i, m * 2);
      if (static_cast<VlDtype>(msg.dtype) == VlDtype::kBf16) {
        kernels::bf16_to_f32(tmp, dst + i, m);
      } else {
        kernels::f16_to_f32(tmp, dst + i, m);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(dst[i])) {
      std::snprintf(f->problem, sizeof f->problem, "vl_features token %zu element %zu is not finite", i / msg.width,
                    i % msg.width);
      return;
    }
  }
  int attended = 0;
  for (std::uint32_t i = 0; i < msg.num_tokens; ++i) {
    if (msg.image_mask[i] > 1 || msg.attention_mask[i] > 1) {
      std::snprintf(f->problem, sizeof f->problem,
                    "vl_features token %u: masks must be 0 or 1 (image %u, attention %u)", i, msg.image_mask[i],
                    msg.attention_mask[i]);
      return;
    }
    attended += msg.attention_mask[i];
  }
  if (attended == 0) {
    std::snprintf(f->problem, sizeof f->problem, "vl_features attention_mask is all zero: no token to attend to");
    return;
  }
  std::memcpy(f->image_mask, msg.image_mask, msg.num_tokens);
  std::memcpy(f->attention_mask, msg.attention_mask, msg.num_tokens);
  f->valid = true;
}

}  // namespace pointact::pipeline
