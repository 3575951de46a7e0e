#include "pointact/rig/backbone_sim.h"

#include <cstring>
#include <random>

#include "pointact/kernels/ops.h"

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

void make_prefix_kv_layer(const PrefixConfig& c, const std::string& instruction, std::uint64_t episode_id,
                          std::uint64_t observation_id, int layer, std::int64_t stamp_ns, msgs::PrefixKv* out) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : instruction) h = (h ^ ch) * 1099511628211ull;
  std::mt19937_64 rng(h + static_cast<std::uint64_t>(layer) * 0x9E3779B97F4A7C15ull);
  std::normal_distribution<float> g(0.0f, 0.5f);
  out->stamp_ns = stamp_ns;
  out->episode_id = episode_id;
  out->observation_id = observation_id;
  out->layer = static_cast<std::uint32_t>(layer);
  out->num_layers = static_cast<std::uint32_t>(c.layers);
  out->num_tokens = static_cast<std::uint32_t>(c.tokens);
  out->kv_width = static_cast<std::uint32_t>(c.kv_width);
  out->dtype = static_cast<std::uint8_t>(msgs::PrefixKvDtype::kBf16);
  std::memset(out->valid, 0, sizeof out->valid);
  for (int t = 0; t < c.tokens; ++t) out->valid[t] = t < c.tokens - c.padding ? 1 : 0;
  const int n = 2 * c.tokens * c.kv_width;  // K then V
  float row[256];
  std::uint16_t bf[256];
  for (int i = 0; i < n; i += 256) {
    const int m = n - i < 256 ? n - i : 256;
    for (int j = 0; j < m; ++j) row[j] = g(rng);
    kernels::f32_to_bf16(row, bf, static_cast<std::size_t>(m));
    std::memcpy(out->data + 2 * static_cast<std::size_t>(i), bf, 2 * static_cast<std::size_t>(m));
  }
  out->data_length = static_cast<std::uint32_t>(2 * n);
}

}  // namespace pointact::rig
