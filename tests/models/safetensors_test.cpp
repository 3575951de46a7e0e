#include "pointact/models/safetensors.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace pointact::models {
namespace {

std::string temp(const std::string& name) { return ::testing::TempDir() + "pointact_st_" + name; }

// Writes raw bytes: an 8-byte little-endian header length, the header, then `data`.
// The header padded with spaces so that the data starts 8-byte aligned, as every real writer does.
void write_raw(const std::string& path, std::string header, const std::string& data,
               std::uint64_t claimed_len = UINT64_MAX) {
  if (claimed_len == UINT64_MAX) header.append((8 - header.size() % 8) % 8, ' ');
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  const std::uint64_t n = claimed_len == UINT64_MAX ? header.size() : claimed_len;
  for (int i = 0; i < 8; ++i) f.put(static_cast<char>(n >> (8 * i)));
  f << header << data;
}

std::string open_error(const std::string& path) {
  std::string err;
  auto f = SafetensorsFile::open(path, &err);
  EXPECT_EQ(f, nullptr) << path << " was accepted";
  return err;
}

TEST(Safetensors, WriteReadRoundTripsEveryDtypeAndMetadata) {
  const std::vector<float> f32 = {1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.0f};
  const std::vector<std::uint16_t> bf16 = {0x3F80, 0xC000, 0x4040};
  const std::vector<std::uint16_t> f16 = {0x3C00, 0x4000};
  const std::vector<std::int8_t> i8 = {-127, 0, 5, 127, 1};
  const std::string path = temp("roundtrip.safetensors");
  // I8 first on purpose: the writer must reorder so wider types stay aligned.
  ASSERT_EQ(write_safetensors(path,
                              {{"a.i8", DType::kI8, {5}, i8.data()},
                               {"b.f32", DType::kF32, {2, 3}, f32.data()},
                               {"c.bf16", DType::kBF16, {3}, bf16.data()},
                               {"d.f16", DType::kF16, {1, 2}, f16.data()},
                               {"e.empty", DType::kF32, {0, 4}, nullptr}},
                              {{"config", "{\"x\": \"quoted \\\" and \\n\"}"}, {"format", "pt"}}),
            "");
  std::string err;
  auto f = SafetensorsFile::open(path, &err);
  ASSERT_NE(f, nullptr) << err;
  ASSERT_EQ(f->tensors().size(), 5u);
  const TensorView* t = f->find("b.f32");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->describe(), "F32 [2, 3]");
  // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison): the bytes must round-trip exactly
  EXPECT_EQ(std::memcmp(t->data, f32.data(), 24), 0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(t->data) % 4, 0u);
  EXPECT_EQ(std::memcmp(f->find("a.i8")->data, i8.data(), 5), 0);
  EXPECT_EQ(std::memcmp(f->find("c.bf16")->data, bf16.data(), 6), 0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(f->find("d.f16")->data) % 2, 0u);
  EXPECT_EQ(f->find("e.empty")->numel(), 0);
  EXPECT_EQ(f->find("missing"), nullptr);
  EXPECT_EQ(f->metadata().at("format"), "pt");
  EXPECT_EQ(f->metadata().at("config"), "{\"x\": \"quoted \\\" and \\n\"}");
}

TEST(Safetensors, ReadsAHandWrittenSpecExample) {
  const std::string path = temp("spec.safetensors");
  write_raw(
      path,
      R"({"weight":{"dtype":"I8","shape":[2,2],"data_offsets":[0,4]},"bias":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
      std::string("\x01\x02\xfe\xff", 4) + std::string("\x00\x00\x80\x3f", 4));
  std::string err;
  auto f = SafetensorsFile::open(path, &err);
  ASSERT_NE(f, nullptr) << err;
  const auto* w = static_cast<const std::int8_t*>(f->find("weight")->data);
  EXPECT_EQ(w[2], -2);
  float b;
  std::memcpy(&b, f->find("bias")->data, 4);
  EXPECT_EQ(b, 1.0f);
}

TEST(Safetensors, TruncatedFilesAreRejected) {
  const std::vector<float> v(100, 1.0f);
  const std::string good = temp("good.safetensors");
  ASSERT_EQ(write_safetensors(good, {{"layer.weight", DType::kF32, {10, 10}, v.data()}}, {}), "");
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{20}, bytes.size() - 1}) {
    const std::string cut = temp("cut.safetensors");
    std::ofstream(cut, std::ios::binary | std::ios::trunc) << bytes.substr(0, keep);
    const std::string err = open_error(cut);
    EXPECT_NE(err.find("truncated"), std::string::npos) << keep << ": " << err;
    if (keep == bytes.size() - 1) {
      EXPECT_NE(err.find("'layer.weight'"), std::string::npos) << err;
    }
  }
}

TEST(Safetensors, OversizedHeaderIsRejectedBeforeParsing) {
  const std::string path = temp("huge.safetensors");
  write_raw(path, "{}", "", 200'000'000);
  EXPECT_NE(open_error(path).find("exceeds the 100 MB limit"), std::string::npos);
}

TEST(Safetensors, OverlappingOffsetsNameBothTensors) {
  const std::string path = temp("overlap.safetensors");
  write_raw(
      path,
      R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
      std::string(12, '\0'));
  const std::string err = open_error(path);
  EXPECT_NE(err.find("'b' overlaps tensor 'a'"), std::string::npos) << err;
}

TEST(Safetensors, WrongDtypeNamesTheTensor) {
  const std::string path = temp("f64.safetensors");
  write_raw(path, R"({"x.weight":{"dtype":"F64","shape":[1],"data_offsets":[0,8]}})", std::string(8, '\0'));
  const std::string err = open_error(path);
  EXPECT_NE(err.find("tensor 'x.weight'"), std::string::npos) << err;
  EXPECT_NE(err.find("dtype 'F64' is not supported"), std::string::npos) << err;
}

TEST(Safetensors, OtherMalformedHeaders) {
  struct Case {
    const char* header;
    std::string data;
    const char* expect;
  };
  const Case cases[] = {
      {"{not json", "", "not valid JSON"},
      {"[1, 2]", "", "not a JSON object"},
      {R"({"t":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", std::string(8, '\0'), "needs 12 bytes"},
      {R"({"t":{"dtype":"F32","shape":[-3],"data_offsets":[0,8]}})", std::string(8, '\0'), "not a non-negative"},
      {R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", std::string(8, '\0'), "begin <= end"},
      {R"({"t":{"dtype":"F32","shape":[2]}})", std::string(8, '\0'), "expected {dtype, shape, data_offsets}"},
      {R"({"t":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", std::string(8, '\0'), "unindexed bytes"},
      {R"({"t":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", std::string(8, '\0'), "trailing bytes"},
      {R"({"__metadata__":{"k":[1]},"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]}})", std::string(1, '\0'),
       "not a string"},
      {R"({"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]},"t":{"dtype":"I8","shape":[1],"data_offsets":[1,2]}})",
       std::string(2, '\0'), "key \"t\" appears twice in one object"},
      // Found in review: the header was read as YAML, so YAML-only syntax passed; and alignment.
      {R"({"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]},"u":{"dtype":"F32","shape":[1],"data_offsets":[1,5]}})",
       std::string(5, '\0'), "data at file offset"},
      {R"({"__metadata__":{"a":"1"},"__metadata__":{"a":"2"},"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]}})",
       std::string(1, '\0'), "key \"__metadata__\" appears twice"},
      {R"({"__metadata__":{"a":"x\u0000y"},"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]}})", std::string(1, '\0'),
       "NUL"},
      {"{t: {dtype: I8, shape: [1], data_offsets: [0, 1]}}", std::string(1, '\0'), "not valid JSON"},
      {R"({"t":{"dtype":"I8","shape":[1],"data_offsets":[0,1]},"u":&a})", std::string(1, '\0'), "not valid JSON"},
      {R"({"t":{"dtype":!!str I8,"shape":[1],"data_offsets":[0,1]}})", std::string(1, '\0'), "not valid JSON"},
      {R"({"t":{"dtype":"F32","shape":[1.0],"data_offsets":[0,4]}})", std::string(4, '\0'), "not a non-negative"},
      {R"({"t":{"dtype":"F32","shape":["1"],"data_offsets":[0,4]}})", std::string(4, '\0'), "not a non-negative"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = temp("bad" + std::to_string(i++) + ".safetensors");
    write_raw(path, c.header, c.data);
    const std::string err = open_error(path);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.header << " → " << err;
    EXPECT_EQ(err.rfind(path, 0), 0u) << "the message starts with the file: " << err;
  }
}

TEST(Checkpoint, ShardedThroughTheIndex) {
  const std::string dir = ::testing::TempDir();
  const std::vector<float> a(4, 1.0f), b(3, 2.0f);
  ASSERT_EQ(write_safetensors(dir + "model-00001-of-00002.safetensors", {{"x.a", DType::kF32, {4}, a.data()}}, {}), "");
  ASSERT_EQ(write_safetensors(dir + "model-00002-of-00002.safetensors", {{"x.b", DType::kF32, {3}, b.data()}}, {}), "");
  const std::string idx = dir + "model.safetensors.index.json";
  std::ofstream(idx)
      << R"({"metadata":{"total_size":28},"weight_map":{"x.a":"model-00001-of-00002.safetensors","x.b":"model-00002-of-00002.safetensors"}})";
  std::string err;
  auto ck = Checkpoint::open(idx, &err);
  ASSERT_NE(ck, nullptr) << err;
  EXPECT_EQ(ck->shards().size(), 2u);
  ASSERT_NE(ck->find("x.b"), nullptr);
  EXPECT_EQ(ck->find("x.b")->describe(), "F32 [3]");
  EXPECT_EQ(ck->tensors().size(), 2u);

  std::ofstream(idx, std::ios::trunc)
      << R"({"weight_map":{"x.a":"model-00001-of-00002.safetensors","x.c":"model-00002-of-00002.safetensors"}})";
  EXPECT_EQ(Checkpoint::open(idx, &err), nullptr);
  EXPECT_NE(err.find("'x.c'"), std::string::npos) << err;
  // The index names the wrong shard for a tensor that exists elsewhere.
  std::ofstream(idx, std::ios::trunc)
      << R"({"weight_map":{"x.a":"model-00002-of-00002.safetensors","x.b":"model-00002-of-00002.safetensors"}})";
  EXPECT_EQ(Checkpoint::open(idx, &err), nullptr);
  EXPECT_NE(err.find("'x.a'"), std::string::npos) << err;
  // Shards must be plain names beside the index, and values must be strings.
  std::ofstream(idx, std::ios::trunc) << R"({"weight_map":{"x.a":"../elsewhere.safetensors"}})";
  EXPECT_EQ(Checkpoint::open(idx, &err), nullptr);
  EXPECT_NE(err.find("not a plain file name"), std::string::npos) << err;
  std::ofstream(idx, std::ios::trunc) << R"({"weight_map":{"x.a":[1]}})";
  EXPECT_EQ(Checkpoint::open(idx, &err), nullptr);
  EXPECT_NE(err.find("is not a string"), std::string::npos) << err;
  // A tensor named twice: JSON parsers disagree on which entry wins, so the index is refused.
  std::ofstream(idx, std::ios::trunc)
      << R"({"weight_map":{"x.a":"model-00001-of-00002.safetensors","x.a":"model-00002-of-00002.safetensors"}})";
  EXPECT_EQ(Checkpoint::open(idx, &err), nullptr);
  EXPECT_NE(err.find("key \"x.a\" appears twice"), std::string::npos) << err;
}

}  // namespace
}  // namespace pointact::models
