// π0.5 expert properties that need no reference (the float64 parity runs as ctest cases beside these):
// the zero-init identity, that d drives the chunk, that the prefix cache follows the observation, that
// thread counts give the same bits, bad inputs and broken checkpoints refused with precise messages, and
// that a device model runs like its checkpoint. Fixtures come from make_fixture.py --arch pi05.
#include "pointact/models/pi05_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "pointact/convert/convert_checkpoint.h"
#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/safetensors.h"

namespace pointact::models {
namespace {

std::string fixture(const char* name) {
  const char* dir = std::getenv("POINTACT_FIXTURE_DIR");
  return std::string(dir != nullptr ? dir : ".") + "/" + name;
}

constexpr int kPrefix = 30;

struct Inputs {
  std::vector<float> k, v, noise;
  std::vector<std::uint8_t> valid;
  Pi05HeadInputs view(const float* d, std::uint64_t id = 0) const {
    Pi05HeadInputs in;
    in.prefix.k = k.data();
    in.prefix.v = v.data();
    in.prefix.num_tokens = static_cast<int>(valid.size());
    in.prefix.valid = valid.data();
    in.prefix.sample_id = id;
    in.noise = noise.data();
    in.displacement_m = d;
    return in;
  }
};

Inputs make_inputs(const Pi05HeadDims& d, int tokens, unsigned seed = 5) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, 1);
  Inputs in;
  const std::size_t kv = static_cast<std::size_t>(d.depth) * tokens * d.kv_heads * d.head_dim;
  in.k.resize(kv);
  in.v.resize(kv);
  in.noise.resize(static_cast<std::size_t>(d.horizon) * d.action_dim);
  for (auto* x : {&in.k, &in.v, &in.noise}) {
    for (float& f : *x) f = n(rng);
  }
  in.valid.assign(tokens, 1);
  for (int t = tokens - 4; t < tokens; ++t) in.valid[t] = 0;  // padding at the end of the prompt
  return in;
}

std::unique_ptr<Pi05Head> load(const std::string& path, std::string* err, int threads = 1,
                               Precision p = Precision::kFp32) {
  std::unique_ptr<Pi05Head> head;
  const Status st = Pi05Head::load(path, kernels::detect_isa_support().best(), kPrefix, threads, p, &head);
  *err = st.message();
  return head;
}

std::vector<float> run(Pi05Head& head, const Pi05HeadInputs& in, kernels::ThreadPool* pool = nullptr) {
  std::vector<float> out(static_cast<std::size_t>(head.dims().horizon) * head.dims().action_dim);
  const Status st = head.run(in, out.data(), pool);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

TEST(Pi05Head, ReadsTheExpertsShapeFromConfigAndTensors) {
  std::string err;
  auto head = load(fixture("pi05_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  const Pi05HeadDims& d = head->dims();
  // make_fixture.py's small size: openpi's "dummy" expert, 3 layers, LeRobot's config.json.
  EXPECT_EQ(d.width, 64);
  EXPECT_EQ(d.depth, 3);
  EXPECT_EQ(d.ffn, 128);
  EXPECT_EQ(d.heads, 8);
  EXPECT_EQ(d.kv_heads, 1);
  EXPECT_EQ(d.head_dim, 16);
  EXPECT_EQ(d.horizon, 5);
  EXPECT_EQ(d.action_dim, 8);
  EXPECT_EQ(d.num_steps, 10);
  EXPECT_EQ(d.spatial_hidden, 64);
  EXPECT_EQ(head->injection(), "adarms_cond");
  // Per layer: 2 adaRMS (64 → 192, bias) + q, k, v, o, gate, up, down (no bias); final adaRMS; in/out
  // projections and the time MLP (bias).
  const std::int64_t per_layer = 2 * (192 * 64 + 192) + 128 * 64 + 2 * 16 * 64 + 64 * 128 + 3 * 128 * 64;
  const std::int64_t rest = (192 * 64 + 192) + (64 * 8 + 64) + (8 * 64 + 8) + 2 * (64 * 64 + 64);
  EXPECT_EQ(head->parameters(), 3 * per_layer + rest);
}

TEST(Pi05Head, ZeroSecondLayerIsBitIdenticalToTheExpertWithoutSpatialPath) {
  std::string err;
  auto zero = load(fixture("pi05_zero_fc2"), &err);
  ASSERT_NE(zero, nullptr) << err;
  auto none = load(fixture("pi05_no_spatial"), &err);
  ASSERT_NE(none, nullptr) << err;
  EXPECT_GT(zero->dims().spatial_hidden, 0);
  EXPECT_EQ(none->dims().spatial_hidden, 0);
  const Inputs in = make_inputs(zero->dims(), kPrefix);
  const float d[3] = {0.3f, -0.2f, 0.1f};
  EXPECT_TRUE(same_bits(run(*zero, in.view(d)), run(*none, in.view(d))));
}

TEST(Pi05Head, DisplacementDrivesTheChunkAndThreadCountsGiveTheSameBits) {
  std::string err;
  auto head = load(fixture("pi05_small"), &err, 3);
  ASSERT_NE(head, nullptr) << err;
  const Inputs in = make_inputs(head->dims(), kPrefix);
  const float d1[3] = {0.12f, -0.05f, 0.2f}, d2[3] = {-0.3f, 0.1f, 0.05f};
  const auto a = run(*head, in.view(d1));
  double diff = 0;
  const auto c = run(*head, in.view(d2));
  for (std::size_t i = 0; i < a.size(); ++i) diff += std::fabs(a[i] - c[i]);
  EXPECT_GT(diff, 1e-3) << "a different d must change the chunk";
  for (int threads : {1, 2, 3}) {
    kernels::ThreadPool pool(threads);
    EXPECT_TRUE(same_bits(run(*head, in.view(d1), &pool), a)) << threads << " threads";
  }
  auto q8 = load(fixture("pi05_small"), &err, 2, Precision::kInt8);
  ASSERT_NE(q8, nullptr) << err;
  kernels::ThreadPool pool(2);
  EXPECT_TRUE(same_bits(run(*q8, in.view(d1), &pool), run(*q8, in.view(d1), nullptr)));
}

TEST(Pi05Head, PrefixCacheFollowsTheObservation) {
  std::string err;
  auto head = load(fixture("pi05_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  Inputs in = make_inputs(head->dims(), kPrefix);
  Inputs other = in;  // another observation's K/V, the same noise
  const Inputs k9 = make_inputs(head->dims(), kPrefix, 9);
  other.k = k9.k;
  other.v = k9.v;
  const auto fresh = run(*head, in.view(nullptr, 0));
  EXPECT_TRUE(same_bits(run(*head, in.view(nullptr, 7)), fresh));
  EXPECT_TRUE(same_bits(run(*head, in.view(nullptr, 7)), fresh)) << "the cached prefix gives the same chunk";
  // Same id: the cache is used (the id names the observation); a new id converts the new K/V.
  const auto cached = run(*head, other.view(nullptr, 7));
  EXPECT_TRUE(same_bits(cached, fresh));
  const auto renewed = run(*head, other.view(nullptr, 8));
  EXPECT_FALSE(same_bits(renewed, fresh));
  EXPECT_TRUE(same_bits(renewed, run(*head, other.view(nullptr, 0))));
  // A changed validity mask under the same id is a new observation (token count and positions change).
  in.valid[3] = 0;
  const auto masked = run(*head, in.view(nullptr, 8));
  EXPECT_TRUE(same_bits(masked, run(*head, in.view(nullptr, 0))));
  EXPECT_FALSE(same_bits(masked, fresh));
  // BF16 K/V (openpi's cache dtype): the same values rounded to bf16 give the chunk of those values.
  Inputs rounded = make_inputs(head->dims(), kPrefix);
  std::vector<std::uint16_t> kb(rounded.k.size()), vb(rounded.v.size());
  kernels::f32_to_bf16(rounded.k.data(), kb.data(), kb.size());
  kernels::f32_to_bf16(rounded.v.data(), vb.data(), vb.size());
  kernels::bf16_to_f32(kb.data(), rounded.k.data(), kb.size());
  kernels::bf16_to_f32(vb.data(), rounded.v.data(), vb.size());
  Pi05HeadInputs b = rounded.view(nullptr, 0);
  b.prefix.k = kb.data();
  b.prefix.v = vb.data();
  b.prefix.type = KvType::kBF16;
  EXPECT_TRUE(same_bits(run(*head, b), run(*head, rounded.view(nullptr, 0))));
}

TEST(Pi05Head, BadPrefixesAreRefused) {
  std::string err;
  auto head = load(fixture("pi05_small"), &err, 1);
  ASSERT_NE(head, nullptr) << err;
  Inputs in = make_inputs(head->dims(), kPrefix);
  std::vector<float> out(static_cast<std::size_t>(head->dims().horizon) * head->dims().action_dim);
  Pi05HeadInputs v = in.view(nullptr);
  v.prefix.num_tokens = 0;
  EXPECT_NE(std::string(head->run(v, out.data(), nullptr).message()).find("prefix of 0 tokens outside [1, 30]"),
            std::string::npos);
  v.prefix.num_tokens = kPrefix + 1;
  EXPECT_FALSE(head->run(v, out.data(), nullptr).is_ok());
  std::fill(in.valid.begin(), in.valid.end(), 0);
  EXPECT_NE(std::string(head->run(in.view(nullptr), out.data(), nullptr).message()).find("none valid"),
            std::string::npos);
  v = in.view(nullptr);
  v.prefix.k = nullptr;
  EXPECT_FALSE(head->run(v, out.data(), nullptr).is_ok());
  kernels::ThreadPool pool(2);
  in.valid.assign(kPrefix, 1);
  EXPECT_NE(std::string(head->run(in.view(nullptr), out.data(), &pool).message()).find("larger than the 1 threads"),
            std::string::npos);
  std::unique_ptr<Pi05Head> none;
  const Status st = Pi05Head::load(fixture("pi05_small"), kernels::Isa::kScalar, kernels::kMaxAttentionKeys, 1,
                                   Precision::kFp32, &none);
  EXPECT_NE(std::string(st.message()).find("prefix capacity 1024 outside [1, 1019]"), std::string::npos)
      << st.message();
}

// A copy of the small fixture with one tensor edited (or dropped), config.json optionally patched.
std::string broken_copy(const std::string& name,
                        const std::function<bool(const TensorView&, TensorToWrite*, std::vector<float>*)>& edit,
                        const std::string& patch_from = "", const std::string& patch_to = "") {
  const std::string src = fixture("pi05_small");
  std::string dst = ::testing::TempDir() + "pointact_pi05_broken_" + name;
  std::filesystem::create_directories(dst);
  for (const char* f : {"config.json", "norm_stats.json"}) {
    std::filesystem::copy_file(src + "/" + f, dst + "/" + f, std::filesystem::copy_options::overwrite_existing);
  }
  if (!patch_from.empty()) {
    std::ifstream in(dst + "/config.json");
    std::string cfg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = cfg.find(patch_from);
    EXPECT_NE(at, std::string::npos) << patch_from;
    if (at != std::string::npos) cfg.replace(at, patch_from.size(), patch_to);
    std::ofstream(dst + "/config.json", std::ios::trunc) << cfg;
  }
  std::string err;
  auto file = SafetensorsFile::open(src + "/model.safetensors", &err);
  EXPECT_NE(file, nullptr) << err;
  std::vector<TensorToWrite> out;
  std::vector<std::vector<float>> storage;
  storage.reserve(file->tensors().size());
  for (const TensorView& t : file->tensors()) {
    TensorToWrite w{t.name, t.dtype, t.shape, t.data};
    storage.emplace_back();
    if (!edit(t, &w, &storage.back())) continue;
    if (!storage.back().empty()) w.data = storage.back().data();
    out.push_back(w);
  }
  EXPECT_EQ(write_safetensors(dst + "/model.safetensors", out, {}), "");
  return dst;
}

TEST(Pi05Head, BrokenCheckpointsAreRefusedWithAPreciseMessage) {
  const std::string k = "model.paligemma_with_expert.gemma_expert.model.layers.1.self_attn.k_proj.weight";
  const std::string ada = "model.paligemma_with_expert.gemma_expert.model.layers.2.post_attention_layernorm.dense.bias";
  auto keep = [](const TensorView&, TensorToWrite*, std::vector<float>*) { return true; };
  struct Case {
    const char* name;
    std::string dir;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"missing tensor",
       broken_copy("missing", [&](const TensorView& t, TensorToWrite*, std::vector<float>*) { return t.name != ada; }),
       {"'" + ada + "' is missing", "expected [192]"}},
      {"wrong shape",
       broken_copy("shape",
                   [&](const TensorView& t, TensorToWrite* w, std::vector<float>* s) {
                     if (t.name == k) {
                       w->shape = {8, 64};
                       s->assign(static_cast<const float*>(t.data), static_cast<const float*>(t.data) + 8 * 64);
                     }
                     return true;
                   }),
       {"'" + k + "'", "expected shape [16, 64], found F32 [8, 64]"}},
      {"wrong dtype",
       broken_copy("dtype",
                   [&](const TensorView& t, TensorToWrite* w, std::vector<float>*) {
                     if (t.name == k) w->dtype = DType::kI8;
                     return true;
                   }),
       {"'" + k + "'", "found I8"}},
      {"NaN weight",
       broken_copy("nan",
                   [&](const TensorView& t, TensorToWrite*, std::vector<float>* s) {
                     if (t.name == k) {
                       s->assign(static_cast<const float*>(t.data), static_cast<const float*>(t.data) + t.numel());
                       (*s)[5] = std::nanf("");
                     }
                     return true;
                   }),
       {"'" + k + "'", "non-finite"}},
      {"unknown variant",
       broken_copy("variant", keep, "\"dummy\"", "\"gemma_7b\""),
       {"config.json", "action_expert_variant 'gemma_7b'", "gemma_300m"}},
      {"config without horizon",
       broken_copy("horizon", keep, "\"chunk_size\"", "\"chunk_sizes\""),
       {"config.json", "action_horizon"}},
      {"action width",
       broken_copy("action", keep, "\"max_action_dim\": 8", "\"max_action_dim\": 7"),
       {"action_in_proj.weight", "expected shape [64, 7], found F32 [64, 8]"}},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(load(c.dir, &err), nullptr) << c.name << " was accepted";
    for (const auto& part : c.expect) EXPECT_NE(err.find(part), std::string::npos) << c.name << ": " << err;
  }
  // A truncated file: the container refuses it before any tensor is read.
  const std::string dir = broken_copy("truncated", keep);
  std::filesystem::resize_file(dir + "/model.safetensors",
                               std::filesystem::file_size(dir + "/model.safetensors") - 100);
  std::string err;
  EXPECT_EQ(load(dir, &err), nullptr);
  EXPECT_NE(err.find("model.safetensors"), std::string::npos) << err;
  EXPECT_NE(err.find("truncated file"), std::string::npos) << err;
  EXPECT_FALSE(Pi05Head::is_pi05(fixture("nowhere")));
  EXPECT_TRUE(Pi05Head::is_pi05(fixture("pi05_small")));
  EXPECT_TRUE(Pi05Head::is_pi05(fixture("pi05_openpi_bf16")));
}

bool convert(const std::string& dir, Precision p, const std::string& injection, const std::string& out,
             std::string* err) {
  convert::Pi05ConvertOptions o;
  o.checkpoint_dir = dir;
  o.precision = p;
  o.injection = injection;
  o.out_path = out;
  o.progress = false;
  std::string report;
  const Status st = convert::convert_pi05_checkpoint(o, &report);
  *err = st.message();
  return st.is_ok();
}

TEST(Pi05Head, DeviceModelRunsLikeItsCheckpointAndKeepsTheInjection) {
  const std::string dir = fixture("pi05_small");
  std::string err;
  auto ck = load(dir, &err, 1, Precision::kInt8);
  ASSERT_NE(ck, nullptr) << err;
  const Inputs x = make_inputs(ck->dims(), kPrefix);
  const float d[3] = {0.2f, 0.1f, -0.1f};
  for (Precision p : {Precision::kFp32, Precision::kInt8}) {
    const std::string out = ::testing::TempDir() + "pointact_pi05_dm.safetensors";
    ASSERT_TRUE(convert(dir, p, "adarms_cond", out, &err)) << err;
    DeviceModel model;
    ASSERT_TRUE(open_device_model(out, &model).is_ok());
    EXPECT_EQ(model.info.architecture, "pi0.5");
    EXPECT_EQ(model.info.pi05.depth, 3);
    // Statistics: openpi's q01 / q99 stored as the min / max the runtime inverts.
    ASSERT_EQ(model.info.normalization.action_min.size(), 8u);
    EXPECT_DOUBLE_EQ(model.info.normalization.action_min[0], -0.02);
    EXPECT_DOUBLE_EQ(model.info.normalization.action_max[6], 0.08);
    std::unique_ptr<Pi05Head> dm;
    ASSERT_TRUE(Pi05Head::load(model, kernels::detect_isa_support().best(), kPrefix, 1, p, &dm).is_ok());
    auto from_ck = load(dir, &err, 1, p);
    ASSERT_NE(from_ck, nullptr) << err;
    EXPECT_TRUE(same_bits(run(*dm, x.view(d)), run(*from_ck, x.view(d))));
    // A GR00T head refuses it by name (pointactd picks the head from the architecture).
    std::unique_ptr<Gr00tHead> gr00t;
    const Status refused = Gr00tHead::load(model, kernels::Isa::kScalar, 20, 1, p, &gr00t);
    EXPECT_NE(std::string(refused.message()).find("holds a pi0.5 model, not a GR00T N1.6 head"), std::string::npos)
        << refused.message();
  }
  const std::string out = ::testing::TempDir() + "pointact_pi05_dm_before.safetensors";
  ASSERT_TRUE(convert(dir, Precision::kFp32, "time_mlp_input", out, &err)) << err;
  std::unique_ptr<Pi05Head> before;
  ASSERT_TRUE(Pi05Head::load(out, kernels::detect_isa_support().best(), kPrefix, 1, Precision::kFp32, &before).is_ok());
  EXPECT_EQ(before->injection(), "time_mlp_input");
  auto after = load(dir, &err);
  EXPECT_FALSE(same_bits(run(*before, x.view(d)), run(*after, x.view(d)))) << "the injection point matters";
  EXPECT_TRUE(same_bits(run(*before, x.view(nullptr)), run(*after, x.view(nullptr))))
      << "without d both variants are the plain expert";
  EXPECT_FALSE(convert(dir, Precision::kFp32, "somewhere", out, &err));
  EXPECT_NE(err.find("'somewhere'"), std::string::npos) << err;
}

TEST(Pi05Head, CostCountsTheWorkOfEveryCall) {
  std::string err;
  auto head = load(fixture("pi05_small"), &err, 1, Precision::kInt8);
  ASSERT_NE(head, nullptr) << err;
  const Pi05HeadDims& d = head->dims();
  const double H = d.horizon, S = d.num_steps, w = d.width, qw = d.heads * d.head_dim, kvw = d.kv_heads * d.head_dim;
  const HeadCost c = head->cost(kPrefix, true, 26);
  // W8A8 per step: q, k, v, o, gate, up, down over the H action tokens, every layer.
  const double token_macs = H * (w * qw + 2 * w * kvw + qw * w + 3 * w * d.ffn);
  EXPECT_DOUBLE_EQ(c.int8_macs, S * d.depth * token_macs);
  // fp32: adaRMS (weight-only, M = steps, once per call), spatial MLP, action in/out per step, attention.
  const double ada = S * (2 * d.depth + 1) * w * 3 * w;
  const double spatial = 3.0 * d.spatial_hidden + d.spatial_hidden * w;
  const double codec = S * H * (d.action_dim * w + w * d.action_dim);
  const double attention = S * d.depth * 2 * H * (26 + H) * qw;
  EXPECT_DOUBLE_EQ(c.fp32_macs, ada + spatial + codec + attention);
  // The attention reads K and V (fp32) of every attended key, every layer and step.
  EXPECT_DOUBLE_EQ(c.kv_bytes, S * d.depth * 2 * (26 + H) * kvw * 4);
  EXPECT_GT(c.weight_bytes, 0);
}

}  // namespace
}  // namespace pointact::models
