// The device model's "pointact" metadata: what the converter writes reads back, and the reader is JSON,
// strictly: YAML-only syntax, repeated keys, NUL characters, non-integer dimensions and missing fields
// are each refused with a message that names the problem.
#include "pointact/models/device_model.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace pointact::models {
namespace {

DeviceModelInfo small_info() {
  DeviceModelInfo info;
  HeadDims& d = info.dims;
  d.hidden = 64;
  d.heads = 2;
  d.head_dim = 32;
  d.ffn = 128;
  d.vl_width = 48;
  d.layers = 4;
  d.out_dim = 64;
  d.state_dim = 16;
  d.action_dim = 8;
  d.state_hidden = 32;
  d.decoder_hidden = 32;
  d.timestep_in = 16;
  d.horizon = 6;
  d.num_steps = 4;
  d.num_buckets = 1000;
  d.spatial_hidden = 64;
  info.embodiment_id = 1;
  info.embodiment_tag = "new_embodiment";
  info.quantization = "none (fp32)";
  info.normalization_json =
      R"({"state": {"eef": {"min": [-1, -2], "max": [1, 2]}}, "action": {"eef": {"min": [0], "max": [0.5]}}})";
  info.source_path = "/ckpt";
  info.source_sha256 = "ab";
  return info;
}

// `text` with its first `from` replaced by `to` (the test fails if `from` is not there).
std::string with(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from << " not in " << text;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(DeviceModelMetadata, WhatIsWrittenReadsBack) {
  const std::string json = device_model_metadata(small_info());
  DeviceModelInfo back;
  const Status st = parse_device_model_metadata(json, "m.safetensors", &back);
  ASSERT_TRUE(st.is_ok()) << st.message() << "\n" << json;
  EXPECT_EQ(back.dims.hidden, 64);
  EXPECT_EQ(back.dims.spatial_hidden, 64);
  EXPECT_EQ(back.dims.num_buckets, 1000);
  EXPECT_EQ(back.embodiment_id, 1);
  EXPECT_EQ(back.embodiment_tag, "new_embodiment");
  EXPECT_EQ(back.source_sha256, "ab");
  ASSERT_EQ(back.normalization.state_min.size(), 2u);
  EXPECT_EQ(back.normalization.state_max[1], 2.0);
  EXPECT_EQ(back.normalization.action_max[0], 0.5);
  EXPECT_EQ(back.injection, small_info().injection);
}

TEST(DeviceModelMetadata, AnythingButStrictJsonIsRefusedWithTheReason) {
  const std::string good = device_model_metadata(small_info());
  const struct {
    std::string text, expect;
  } cases[] = {
      {"", "not valid JSON"},
      {good.substr(0, good.size() / 2), "not valid JSON"},
      {"format: pointact-device-model\nformat_version: 1\n", "not valid JSON"},  // YAML, not JSON
      {with(good, "\"hidden\":64", "\"hidden\":64.0"), "metadata.dims.hidden is not an integer"},
      {with(good, "\"hidden\":64", "\"hidden\":\"64\""), "metadata.dims.hidden is not an integer"},
      {with(good, "\"hidden\":64", "\"hidden\":4294967360"), "metadata.dims.hidden is not an integer"},
      {with(good, "\"hidden\":64", "\"hidden\":64,\"hidden\":8"), "key \"hidden\" appears twice"},
      {with(good, "\"hidden\":64,", ""), "metadata.dims.hidden is missing"},
      {with(good, "\"new_embodiment\"", "\"new\\u0000embodiment\""), "NUL"},
      {with(good, "\"format_version\":1", "\"format_version\":2"), "not a format-1 pointact device model"},
      {with(good, "\"present\":true", "\"present\":1"), "present is not true or false"},
      {with(good, "[0.5]", "[1e999]"), "not valid JSON"},
      {with(good, "\"hidden\":64", "\"hidden\":0"), "hidden = 0 outside"},
  };
  for (const auto& c : cases) {
    DeviceModelInfo info;
    const Status st = parse_device_model_metadata(c.text, "m.safetensors", &info);
    EXPECT_FALSE(st.is_ok()) << c.text;
    EXPECT_NE(std::string(st.message()).find(c.expect), std::string::npos) << st.message() << "\n" << c.text;
    EXPECT_EQ(std::string(st.message()).rfind("m.safetensors", 0), 0u) << st.message();
  }
}

// GR00T concatenates each group's keys in the order statistics.json lists them, not sorted by name.
TEST(DeviceModelMetadata, NormalizationKeepsTheStatisticsKeyOrder) {
  Normalization n;
  const Status st =
      parse_normalization(R"({"state": {"z_arm": {"min": [-3], "max": [3]}, "a_hand": {"min": [-1], "max": [1]}},)"
                          R"( "action": {"wrist": {"min": [5], "max": [6]}, "base": {"min": [0, 1], "max": [2, 3]}}})",
                          &n);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_EQ(n.state_min, (std::vector<double>{-3, -1}));
  EXPECT_EQ(n.action_max, (std::vector<double>{6, 2, 3}));
}

}  // namespace
}  // namespace pointact::models
