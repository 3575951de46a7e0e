#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "pointact/kernels/ops.h"
#include "pointact/pipeline/vl_features.h"

namespace pointact::pipeline {
namespace {

std::unique_ptr<msgs::VlFeatures> sample(int tokens, int width, std::uint8_t dtype) {
  auto m = std::make_unique<msgs::VlFeatures>();
  std::memset(m.get(), 0, sizeof(msgs::VlFeatures));
  m->stamp_ns = 1'700'000'000'000'000'000LL;
  m->episode_id = 3;
  m->num_tokens = static_cast<std::uint32_t>(tokens);
  m->width = static_cast<std::uint32_t>(width);
  m->dtype = dtype;
  const std::size_t n = static_cast<std::size_t>(tokens) * width;
  for (std::size_t i = 0; i < n; ++i) {
    const float v = 0.25f * static_cast<float>(i % 17) - 2.0f;
    if (dtype == pointact_msgs_msg_VlFeatures_Constants_DTYPE_F32) {
      std::memcpy(m->data + 4 * i, &v, 4);
    } else {
      std::uint16_t h = 0;
      if (dtype == pointact_msgs_msg_VlFeatures_Constants_DTYPE_BF16) kernels::f32_to_bf16(&v, &h, 1);
      else kernels::f32_to_f16(&v, &h, 1);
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
    convert_vl_features(*m, 8, 16, 42, &f);
    ASSERT_TRUE(f.valid) << f.problem;
    EXPECT_EQ(f.sample_id, 42u);
    EXPECT_EQ(f.num_tokens, 5);
    for (int i = 0; i < 40; ++i) EXPECT_EQ(f.data[static_cast<std::size_t>(i)], 0.25f * static_cast<float>(i % 17) - 2.0f);
    EXPECT_EQ(f.image_mask[1], 1);
    EXPECT_EQ(f.image_mask[2], 0);
  }
}

TEST(VlFeatures, RejectsEveryInconsistencyWithAReason) {
  const struct {
    const char* expect;
    void (*mutate)(msgs::VlFeatures*);
  } cases[] = {
      {"width 9", [](msgs::VlFeatures* m) { m->width = 9; }},
      {"expected 1..16", [](msgs::VlFeatures* m) { m->num_tokens = 0; }},
      {"expected 1..16", [](msgs::VlFeatures* m) { m->num_tokens = 17; }},
      {"dtype 7", [](msgs::VlFeatures* m) { m->dtype = 7; }},
      {"data_length", [](msgs::VlFeatures* m) { m->data_length -= 4; }},
      {"not finite", [](msgs::VlFeatures* m) { const float v = INFINITY; std::memcpy(m->data + 8, &v, 4); }},
      {"all zero", [](msgs::VlFeatures* m) { std::memset(m->attention_mask, 0, sizeof m->attention_mask); }},
      {"0 or 1", [](msgs::VlFeatures* m) { m->image_mask[1] = 2; }},
      {"not a time", [](msgs::VlFeatures* m) { m->stamp_ns = 0; }},
  };
  for (const auto& c : cases) {
    auto m = sample(5, 8, 0);
    c.mutate(m.get());
    VlFeaturesFrame f;
    reserve_vl_frame(16, 8, &f);
    convert_vl_features(*m, 8, 16, 1, &f);
    EXPECT_FALSE(f.valid) << c.expect;
    EXPECT_NE(std::string(f.problem).find(c.expect), std::string::npos) << f.problem;
  }
}

TEST(VlFeatures, ASelfConsistentSampleLargerThanTheWireBoundIsRefusedNotRead) {
  // 200 tokens × 2048 × f32 = 1.6 MB claims more than the 1 MiB data field holds.
  auto m = sample(1, 8, 0);
  m->num_tokens = 200;
  m->width = 2048;
  m->data_length = 200u * 2048u * 4u;
  for (int i = 0; i < 200; ++i) m->attention_mask[i] = 1;
  VlFeaturesFrame f;
  reserve_vl_frame(256, 2048, &f);
  convert_vl_features(*m, 2048, 256, 1, &f);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(std::string(f.problem).find("exceed"), std::string::npos) << f.problem;
}

}  // namespace
}  // namespace pointact::pipeline
