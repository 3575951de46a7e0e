#include "pointact/rig/backbone_sim.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "pointact/kernels/ops.h"

namespace pointact::rig {

namespace {

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
  return h;
}

std::vector<std::string> words_of(const std::string& text, int max_words) {
  std::vector<std::string> words;
  std::string w;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const unsigned char ch = i < text.size() ? static_cast<unsigned char>(text[i]) : ' ';
    if (std::isalnum(ch) != 0) {
      w.push_back(static_cast<char>(std::tolower(ch)));
    } else if (!w.empty()) {
      if (static_cast<int>(words.size()) < max_words) words.push_back(w);
      w.clear();
    }
  }
  return words;
}

}  // namespace

int count_words(const std::string& instruction) { return static_cast<int>(words_of(instruction, 1 << 30).size()); }

int vl_token_count(const BackboneConfig& c, const std::string& instruction) {
  return c.grid_cols * c.grid_rows + std::min(count_words(instruction), c.max_text_tokens);
}

int compute_vl_tokens(const BackboneConfig& c, const std::uint8_t* rgb, int width, int height,
                      const std::string& instruction, float* tokens, std::uint8_t* image_mask,
                      std::uint8_t* attention_mask) {
  const int image_tokens = c.grid_cols * c.grid_rows;
  // The projection and the position embeddings: fixed for the seed (a frozen random "vision encoder").
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> proj(static_cast<std::size_t>(c.width) * kPatchValues);
  const float proj_scale = 1.0f / std::sqrt(static_cast<float>(kPatchValues));
  for (float& w : proj) w = g(rng) * proj_scale;
  float cell[kPatchValues];
  for (int py = 0; py < c.grid_rows; ++py) {
    for (int px = 0; px < c.grid_cols; ++px) {
      // Mean colour of each cell of the patch, centred to [-1, 1].
      for (int cy = 0; cy < kPatchCells; ++cy) {
        for (int cx = 0; cx < kPatchCells; ++cx) {
          const int x0 = (px * kPatchCells + cx) * width / (c.grid_cols * kPatchCells);
          const int x1 = (px * kPatchCells + cx + 1) * width / (c.grid_cols * kPatchCells);
          const int y0 = (py * kPatchCells + cy) * height / (c.grid_rows * kPatchCells);
          const int y1 = (py * kPatchCells + cy + 1) * height / (c.grid_rows * kPatchCells);
          double sum[3] = {0, 0, 0};
          for (int y = y0; y < y1; ++y) {
            const std::uint8_t* row = rgb + (static_cast<std::size_t>(y) * width + x0) * 3;
            for (int x = x0; x < x1; ++x, row += 3) sum[0] += row[0], sum[1] += row[1], sum[2] += row[2];
          }
          const double n = std::max(1, (x1 - x0) * (y1 - y0)) * 255.0;
          for (int k = 0; k < 3; ++k)
            cell[(cy * kPatchCells + cx) * 3 + k] = static_cast<float>(2.0 * sum[k] / n - 1.0);
        }
      }
      const int t = py * c.grid_cols + px;
      float* out = tokens + static_cast<std::size_t>(t) * c.width;
      for (int j = 0; j < c.width; ++j) {
        float acc = 0.5f * g(rng);  // the patch's position embedding
        const float* w = proj.data() + static_cast<std::size_t>(j) * kPatchValues;
        for (int k = 0; k < kPatchValues; ++k) acc += w[k] * cell[k];
        out[j] = acc;
      }
      image_mask[t] = 1;
      attention_mask[t] = 1;
    }
  }
  // One embedding per word, fixed for the seed and the word alone: a new sentence of known words is a
  // new combination of known tokens, as it is for a VLM.
  const std::vector<std::string> words = words_of(instruction, c.max_text_tokens);
  for (std::size_t i = 0; i < words.size(); ++i) {
    std::mt19937_64 wr(fnv1a(words[i], c.seed));
    std::normal_distribution<float> gw(0.0f, 1.0f);  // its own: a cached draw of another stream never leaks in
    const int t = image_tokens + static_cast<int>(i);
    float* out = tokens + static_cast<std::size_t>(t) * c.width;
    for (int j = 0; j < c.width; ++j) out[j] = gw(wr);
    image_mask[t] = 0;
    attention_mask[t] = 1;
  }
  return image_tokens + static_cast<int>(words.size());
}

bool make_vl_features(const BackboneConfig& c, const std::uint8_t* rgb, int width, int height,
                      const std::string& instruction, std::uint64_t episode_id, std::int64_t stamp_ns,
                      msgs::VlFeatures* out) {
  const int n = vl_token_count(c, instruction);
  if (rgb == nullptr || width < c.grid_cols * kPatchCells || height < c.grid_rows * kPatchCells ||
      n > static_cast<int>(msgs::kVlMaxTokens) ||
      static_cast<std::size_t>(n) * static_cast<std::size_t>(c.width) * 4 > sizeof out->data) {
    return false;
  }
  std::vector<float> tokens(static_cast<std::size_t>(n) * c.width);
  std::memset(out->image_mask, 0, sizeof out->image_mask);
  std::memset(out->attention_mask, 0, sizeof out->attention_mask);
  compute_vl_tokens(c, rgb, width, height, instruction, tokens.data(), out->image_mask, out->attention_mask);
  out->stamp_ns = stamp_ns;
  out->episode_id = episode_id;
  out->num_tokens = static_cast<std::uint32_t>(n);
  out->width = static_cast<std::uint32_t>(c.width);
  out->dtype = static_cast<std::uint8_t>(msgs::VlDtype::kF32);
  std::memcpy(out->data, tokens.data(), tokens.size() * 4);
  out->data_length = static_cast<std::uint32_t>(tokens.size() * 4);
  return true;
}

void make_prefix_kv_layer(const PrefixConfig& c, const std::string& instruction, std::uint64_t episode_id,
                          std::uint64_t observation_id, int layer, std::int64_t stamp_ns, msgs::PrefixKv* out) {
  const std::uint64_t h = fnv1a(instruction);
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
