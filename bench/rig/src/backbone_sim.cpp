#include "pointact/rig/backbone_sim.h"

#include <cstring>
#include <random>

namespace pointact::rig {

void make_vl_features(const BackboneConfig& c, const std::string& instruction, std::uint64_t episode_id,
                      std::int64_t stamp_ns, msgs::VlFeatures* out) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the text: features depend on the instruction only
  for (unsigned char ch : instruction) h = (h ^ ch) * 1099511628211ull;
  std::mt19937_64 rng(h);
  std::normal_distribution<float> g(0.0f, 0.5f);
  out->stamp_ns = stamp_ns;
  out->episode_id = episode_id;
  out->num_tokens = static_cast<std::uint32_t>(c.tokens);
  out->width = static_cast<std::uint32_t>(c.width);
  out->dtype = static_cast<std::uint8_t>(msgs::VlDtype::kF32);
  std::memset(out->image_mask, 0, sizeof out->image_mask);
  std::memset(out->attention_mask, 0, sizeof out->attention_mask);
  for (int i = 0; i < c.tokens; ++i) {
    out->image_mask[i] = i < c.image_tokens ? 1 : 0;
    out->attention_mask[i] = 1;
  }
  for (int i = 0; i < c.tokens * c.width; ++i) {
    const float v = g(rng);
    std::memcpy(out->data + 4 * i, &v, 4);
  }
  out->data_length = static_cast<std::uint32_t>(c.tokens * c.width * 4);
}

}  // namespace pointact::rig
