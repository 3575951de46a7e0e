// π0.5's prefix K/V assembly at the DDS boundary: an observation is whole only when every layer of one
// observation id arrived with shapes that match the model and each other; anything else is refused with
// its reason, and a half-sent observation is never handed on.
#include "pointact/pipeline/prefix_kv.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace pointact::pipeline {
namespace {

constexpr std::int64_t kStamp = 1'700'000'000'000'000'000;
const PrefixKvShape kShape{3, 4, 8};  // 3 layers, KV width 4, up to 8 tokens

struct Layer {
  std::vector<std::uint8_t> valid = std::vector<std::uint8_t>(8, 0), data = std::vector<std::uint8_t>(1024, 0);
  PrefixKvLayerView view;
  Layer(std::uint64_t obs, std::uint32_t layer, std::uint32_t tokens = 5) {
    for (std::uint32_t t = 0; t < tokens; ++t) valid[t] = t < tokens - 1 ? 1 : 0;
    const std::uint32_t n = 2 * tokens * 4;  // K then V
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint16_t bf16 = static_cast<std::uint16_t>(0x3F80 + layer * 16 + i % 7);  // finite: ~1.x
      std::memcpy(data.data() + 2 * i, &bf16, 2);
    }
    view.stamp_ns = kStamp;
    view.episode_id = 7;
    view.observation_id = obs;
    view.layer = layer;
    view.num_layers = 3;
    view.num_tokens = tokens;
    view.kv_width = 4;
    view.dtype = 1;
    view.valid = valid.data();
    view.valid_capacity = valid.size();
    view.data = data.data();
    view.data_length = 2 * n;
    view.data_capacity = data.size();
  }
};

struct Assembler {
  PrefixKvFrame frame;
  PrefixKvAssembly assembly;
  std::uint64_t id = 0;
  Assembler() { reserve_prefix_frame(kShape, &frame); }
  bool add(const Layer& l) { return add_prefix_layer(l.view, kShape, ++id, &assembly, &frame); }
};

TEST(PrefixKv, WholeOnlyWhenEveryLayerOfOneObservationArrivedInAnyOrder) {
  Assembler a;
  EXPECT_FALSE(a.add(Layer(1, 2)));
  EXPECT_FALSE(a.add(Layer(1, 0)));
  EXPECT_FALSE(a.add(Layer(1, 0))) << "a duplicate layer is not progress";
  ASSERT_TRUE(a.add(Layer(1, 1)));
  EXPECT_TRUE(a.frame.valid) << a.frame.problem;
  EXPECT_EQ(a.frame.num_tokens, 5);
  EXPECT_EQ(a.frame.episode_id, 7u);
  EXPECT_TRUE(a.frame.bf16);
  EXPECT_EQ(a.frame.token_valid[3], 1);
  EXPECT_EQ(a.frame.token_valid[4], 0);
  // Layer l's K at l · tokens · width, its V at the same offset of frame.v: exactly the wire's bytes.
  const Layer l1(1, 1);
  EXPECT_EQ(std::memcmp(a.frame.k.data() + 1 * 5 * 4, l1.data.data(), 5 * 4 * 2), 0);
  EXPECT_EQ(std::memcmp(a.frame.v.data() + 1 * 5 * 4, l1.data.data() + 5 * 4 * 2, 5 * 4 * 2), 0);
}

TEST(PrefixKv, ANewObservationDropsAHalfAssembledOne) {
  Assembler a;
  EXPECT_FALSE(a.add(Layer(1, 0)));
  EXPECT_FALSE(a.add(Layer(1, 1)));
  EXPECT_FALSE(a.add(Layer(2, 0))) << "observation 2 starts over";
  EXPECT_FALSE(a.add(Layer(2, 1)));
  EXPECT_FALSE(a.add(Layer(1, 2))) << "observation 1's last layer must not complete a mix";
  EXPECT_FALSE(a.frame.valid);
}

TEST(PrefixKv, RefusesWhatDoesNotMatchTheModelOrItsFirstLayer) {
  const struct {
    const char* name;
    void (*edit)(Layer*);
    const char* expect;
  } cases[] = {
      {"layer count", [](Layer* l) { l->view.num_layers = 4; }, "the model's expert has 3 layers"},
      {"layer index", [](Layer* l) { l->view.layer = 3; }, "layer 3 of 3"},
      {"KV width", [](Layer* l) { l->view.kv_width = 8; }, "kv_width 8"},
      {"too many tokens", [](Layer* l) { l->view.num_tokens = 9; }, "expected 1..8"},
      {"no tokens", [](Layer* l) { l->view.num_tokens = 0; }, "has 0 tokens"},
      {"f32", [](Layer* l) { l->view.dtype = 0; }, "dtype 0"},
      {"data length", [](Layer* l) { l->view.data_length = 10; }, "data_length 10, expected 80"},
      {"mask value", [](Layer* l) { l->valid[2] = 3; }, "valid[2] = 3"},
      {"all masked", [](Layer* l) { std::fill(l->valid.begin(), l->valid.end(), 0); }, "valid is all zero"},
      {"NaN",
       [](Layer* l) {
         const std::uint16_t nan = 0x7FC1;
         std::memcpy(l->data.data() + 2 * 6, &nan, 2);
       },
       "token 1 element 2 is not finite"},
      {"infinity in V",
       [](Layer* l) {
         const std::uint16_t inf = 0xFF80;
         std::memcpy(l->data.data() + 2 * (20 + 3), &inf, 2);
       },
       "token 0 element 3 is not finite"},
      {"stamp", [](Layer* l) { l->view.stamp_ns = -5; }, "is not a time"},
  };
  for (const auto& c : cases) {
    Assembler a;
    Layer bad(1, 0);
    c.edit(&bad);
    ASSERT_TRUE(a.add(bad)) << c.name << ": a refused layer publishes the refusal";
    EXPECT_FALSE(a.frame.valid) << c.name;
    EXPECT_NE(std::string(a.frame.problem).find(c.expect), std::string::npos) << c.name << ": " << a.frame.problem;
    EXPECT_FALSE(a.add(Layer(1, 1))) << c.name << ": the refused observation's other layers are ignored";
    EXPECT_FALSE(a.add(Layer(1, 2))) << c.name;
    EXPECT_FALSE(a.add(Layer(1, 0))) << c.name << ": even a good copy of the refused layer does not revive it";
    EXPECT_FALSE(a.frame.valid) << c.name;
    // The next observation is assembled normally.
    EXPECT_FALSE(a.add(Layer(2, 0)));
    EXPECT_FALSE(a.add(Layer(2, 1)));
    EXPECT_TRUE(a.add(Layer(2, 2))) << c.name;
    EXPECT_TRUE(a.frame.valid) << c.name << ": " << a.frame.problem;
  }
  // Layers of one observation that disagree with its first (token count, dtype, mask).
  const struct {
    const char* name;
    void (*edit)(Layer*);
    const char* expect;
  } later[] = {
      {"tokens", [](Layer* l) { *l = Layer(1, 1, 6); }, "disagrees with its first layer"},
      {"dtype", [](Layer* l) { l->view.dtype = 2; }, "disagrees with its first layer"},
      {"stamp", [](Layer* l) { l->view.stamp_ns += 1; }, "disagrees with its first layer"},
      {"mask", [](Layer* l) { l->valid[0] = 0; }, "validity mask differs"},
  };
  for (const auto& c : later) {
    Assembler a;
    EXPECT_FALSE(a.add(Layer(1, 0)));
    Layer bad(1, 1);
    c.edit(&bad);
    ASSERT_TRUE(a.add(bad)) << c.name;
    EXPECT_FALSE(a.frame.valid) << c.name;
    EXPECT_NE(std::string(a.frame.problem).find(c.expect), std::string::npos) << c.name << ": " << a.frame.problem;
  }
}

TEST(PrefixKv, HalfPrecisionIsCheckedWithItsOwnExponent) {
  // 0x7C00: IEEE half's infinity, but a finite bf16 (≈ 2.6e36). Each dtype is checked with its exponent.
  const std::uint16_t bits = 0x7C00;
  for (std::uint8_t dtype : {1, 2}) {
    Assembler a;
    Layer l0(1, 0), l1(1, 1), l2(1, 2);
    for (Layer* l : {&l0, &l1, &l2}) l->view.dtype = dtype;
    std::memcpy(l2.data.data(), &bits, 2);
    EXPECT_FALSE(a.add(l0));
    EXPECT_FALSE(a.add(l1));
    ASSERT_TRUE(a.add(l2));
    EXPECT_EQ(a.frame.valid, dtype == 1) << "dtype " << int{dtype} << ": " << a.frame.problem;
    EXPECT_EQ(a.frame.bf16, dtype == 1);
  }
}

}  // namespace
}  // namespace pointact::pipeline
