#include "pointact/pipeline/vl_features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "pointact/kernels/ops.h"

namespace pointact::pipeline {
namespace {

// A received sample as the node holds it (the DDS type's layout, without DDS): fixed-capacity fields.
struct Sample {
  std::int64_t stamp_ns = 0;
  std::uint64_t episode_id = 0;
  std::uint32_t num_tokens = 0, width = 0;
  std::uint8_t dtype = 0;
  std::uint8_t image_mask[kMaxVlTokens] = {};
  std::uint8_t attention_mask[kMaxVlTokens] = {};
  std::uint32_t data_length = 0;
  std::uint8_t data[1 << 16] = {};
  VlFeaturesView view() const {
    VlFeaturesView v;
    v.stamp_ns = stamp_ns;
    v.episode_id = episode_id;
    v.num_tokens = num_tokens;
    v.width = width;
    v.dtype = dtype;
    v.image_mask = image_mask;
    v.attention_mask = attention_mask;
    v.mask_capacity = sizeof image_mask;
    v.data = data;
    v.data_length = data_length;
    v.data_capacity = sizeof data;
    return v;
  }
};

std::unique_ptr<Sample> sample(int tokens, int width, std::uint8_t dtype) {
  auto m = std::make_unique<Sample>();
  m->stamp_ns = 1'700'000'000'000'000'000LL;
  m->episode_id = 3;
  m->num_tokens = static_cast<std::uint32_t>(tokens);
  m->width = static_cast<std::uint32_t>(width);
  m->dtype = dtype;
  const std::size_t n = static_cast<std::size_t>(tokens) * width;
  for (std::size_t i = 0; i < n; ++i) {
    const float v = 0.25f * static_cast<float>(i % 17) - 2.0f;
    if (dtype == static_cast<std::uint8_t>(VlDtype::kF32)) {
      std::memcpy(m->data + 4 * i, &v, 4);
    } else {
      std::uint16_t h = 0;
      if (dtype == static_cast<std::uint8_t>(VlDtype::kBf16)) {
        kernels::f32_to_bf16(&v, &h, 1);
      } else {
        kernels::f32_to_f16(&v, &h, 1);
      }
      std::memcpy(m->data + 2 * i, &h, 2);
    }
  }
  m->data_length = static_cast<std::uint32_t>(n * (dtype == 0 ? 4 : 2));
  for (int i = 0; i < tokens; ++i) m->image_mask[i] = i < 2, m->attention_mask[i] = 1;
  return m;
}

TEST(VlFeatures, ConvertsEveryDtypeExactlyForRepresentableValues) {
  for (std::uint8_t dt : {0, 1, 2}) {
    auto m = sample(5, 8, dt);
    VlFeaturesFrame f;
    reserve_vl_frame(16, 8, &f);
    convert_vl_features(m->view(), 8, 16, 42, &f);
    ASSERT_TRUE(f.valid) << f.problem;
    EXPECT_EQ(f.sample_id, 42u);
    EXPECT_EQ(f.num_tokens, 5);
    for (int i = 0; i < 40; ++i)
      EXPECT_EQ(f.data[static_cast<std::size_t>(i)], 0.25f * static_cast<float>(i % 17) - 2.0f);
    EXPECT_EQ(f.image_mask[1], 1);
    EXPECT_EQ(f.image_mask[2], 0);
  }
}

TEST(VlFeatures, RejectsEveryInconsistencyWithAReason) {
  const struct {
    const char* expect;
    void (*mutate)(Sample*);
  } cases[] = {
      {"width 9", [](Sample* m) { m->width = 9; }},
      {"expected 1..16", [](Sample* m) { m->num_tokens = 0; }},
      {"expected 1..16", [](Sample* m) { m->num_tokens = 17; }},
      {"dtype 7", [](Sample* m) { m->dtype = 7; }},
      {"data_length", [](Sample* m) { m->data_length -= 4; }},
      {"not finite",
       [](Sample* m) {
         const float v = INFINITY;
         std::memcpy(m->data + 8, &v, 4);
       }},
      {"all zero", [](Sample* m) { std::memset(m->attention_mask, 0, sizeof m->attention_mask); }},
      {"0 or 1", [](Sample* m) { m->image_mask[1] = 2; }},
      {"not a time", [](Sample* m) { m->stamp_ns = 0; }},
  };
  for (const auto& c : cases) {
    auto m = sample(5, 8, 0);
    c.mutate(m.get());
    VlFeaturesFrame f;
    reserve_vl_frame(16, 8, &f);
    convert_vl_features(m->view(), 8, 16, 1, &f);
    EXPECT_FALSE(f.valid) << c.expect;
    EXPECT_NE(std::string(f.problem).find(c.expect), std::string::npos) << f.problem;
  }
}

TEST(VlFeatures, ASelfConsistentSampleLargerThanTheWireBoundIsRefusedNotRead) {
  // 200 tokens × 2048 × f32 = 1.6 MB claims more than the data field holds.
  auto m = sample(1, 8, 0);
  m->num_tokens = 200;
  m->width = 2048;
  m->data_length = 200u * 2048u * 4u;
  for (int i = 0; i < 200; ++i) m->attention_mask[i] = 1;
  VlFeaturesFrame f;
  reserve_vl_frame(256, 2048, &f);
  convert_vl_features(m->view(), 2048, 256, 1, &f);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(std::string(f.problem).find("exceed"), std::string::npos) << f.problem;
}

}  // namespace
}  // namespace pointact::pipeline
