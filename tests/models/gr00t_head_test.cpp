// Head properties that need no reference: the paper's zero-init identity, that d drives the output, and
// that broken checkpoints are refused with a precise message. Fixtures come from make_fixture.py (ctest
// fixtures); their folders arrive in POINTACT_FIXTURE_DIR.
#include "pointact/models/gr00t_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "pointact/convert/convert_checkpoint.h"

namespace pointact::models {
namespace {

using kernels::Isa;

std::string fixture(const char* name) {
  const char* dir = std::getenv("POINTACT_FIXTURE_DIR");
  return std::string(dir != nullptr ? dir : ".") + "/" + name;
}

struct Inputs {
  std::vector<float> state, vl, noise;
  std::vector<std::uint8_t> img, att;
  Gr00tHeadInputs view(const float* d) const {
    Gr00tHeadInputs in;
    in.state = state.data();
    in.vl = vl.data();
    in.num_vl = static_cast<int>(img.size());
    in.image_mask = img.data();
    in.attention_mask = att.data();
    in.noise = noise.data();
    in.displacement_m = d;
    return in;
  }
};

Inputs make_inputs(const Gr00tHeadDims& d, int num_vl) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0, 1);
  Inputs in;
  in.state.resize(d.state_dim);
  in.vl.resize(static_cast<std::size_t>(num_vl) * d.vl_width);
  in.noise.resize(static_cast<std::size_t>(d.horizon) * d.action_dim);
  for (auto* v : {&in.state, &in.vl, &in.noise}) {
    for (float& x : *v) x = n(rng);
  }
  in.img.assign(num_vl, 0);
  in.att.assign(num_vl, 1);
  for (int i = 2; i < num_vl / 2; ++i) in.img[i] = 1;
  return in;
}

// The converter, as pointact-convert calls it (no progress bar in test logs); false with *err on failure.
bool convert_to(const std::string& dir, const std::string& embodiment, Precision precision,
                const std::string& spatial_mlp, const std::string& out, std::string* report, std::string* err) {
  convert::ConvertOptions o;
  o.checkpoint_dir = dir;
  o.embodiment = embodiment;
  o.precision = precision;
  o.spatial_mlp_path = spatial_mlp;
  o.out_path = out;
  o.progress = false;
  const Status st = convert::convert_checkpoint(o, report);
  *err = st.message();
  return st.is_ok();
}

std::vector<float> run(Gr00tHead& head, const Inputs& in, const float* d) {
  std::vector<float> out(static_cast<std::size_t>(head.dims().horizon) * head.dims().action_dim);
  const Status st = head.run(in.view(d), out.data(), nullptr);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return out;
}

std::unique_ptr<Gr00tHead> load(const std::string& dir, std::string* err) {
  return Gr00tHead::load(dir, 1, kernels::detect_isa_support().best(), 20, 1, err);
}

TEST(Gr00tHead, ZeroSecondLayerIsBitIdenticalToTheHeadWithoutSpatialPath) {
  std::string err;
  auto zero = load(fixture("fixture_zero_fc2"), &err);
  ASSERT_NE(zero, nullptr) << err;
  auto none = load(fixture("fixture_no_spatial"), &err);
  ASSERT_NE(none, nullptr) << err;
  EXPECT_GT(zero->dims().spatial_hidden, 0);
  EXPECT_EQ(none->dims().spatial_hidden, 0);
  const Inputs in = make_inputs(zero->dims(), 20);
  const float d[3] = {0.3f, -0.2f, 0.1f};
  const std::vector<float> with_mlp = run(*zero, in, d);
  const std::vector<float> without = run(*none, in, d);
  ASSERT_EQ(with_mlp.size(), without.size());
  EXPECT_EQ(std::memcmp(with_mlp.data(), without.data(), sizeof(float) * with_mlp.size()), 0);
}

TEST(Gr00tHead, DisplacementDrivesTheChunkAndRunsAreRepeatable) {
  std::string err;
  auto head = load(fixture("fixture_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  const Inputs in = make_inputs(head->dims(), 20);
  const float d1[3] = {0.12f, -0.05f, 0.2f}, d2[3] = {-0.3f, 0.1f, 0.05f};
  const auto a = run(*head, in, d1), b = run(*head, in, d1), c = run(*head, in, d2);
  EXPECT_EQ(a, b) << "the same inputs give the identical chunk";
  double diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff += std::fabs(a[i] - c[i]);
  EXPECT_GT(diff, 1e-3) << "a different d must change the chunk";
}

// Copies the small fixture with one tensor edited (or dropped) through `edit`.
std::string broken_copy(const std::string& name,
                        const std::function<bool(const TensorView&, TensorToWrite*, std::vector<float>*)>& edit,
                        const std::string& config_patch_from = "", const std::string& config_patch_to = "") {
  const std::string src = fixture("fixture_small");
  std::string dst = ::testing::TempDir() + "pointact_broken_" + name;
  std::filesystem::create_directories(dst);
  for (const char* f : {"config.json", "statistics.json", "embodiment_id.json", "processor_config.json"}) {
    std::filesystem::copy_file(src + "/" + f, dst + "/" + f, std::filesystem::copy_options::overwrite_existing);
  }
  if (!config_patch_from.empty()) {
    std::ifstream in(dst + "/config.json");
    std::string cfg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = cfg.find(config_patch_from);
    EXPECT_NE(at, std::string::npos);
    cfg.replace(at, config_patch_from.size(), config_patch_to);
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

TEST(Gr00tHead, BrokenCheckpointsAreRefusedWithAPreciseMessage) {
  const std::string q = "action_head.model.transformer_blocks.2.attn1.to_q.weight";
  struct Case {
    const char* name;
    std::string dir;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"missing tensor",
       broken_copy("missing", [&](const TensorView& t, TensorToWrite*, std::vector<float>*) { return t.name != q; }),
       {"'" + q + "' is missing", "expected [64, 64]"}},
      {"wrong shape",
       broken_copy("shape",
                   [&](const TensorView& t, TensorToWrite* w, std::vector<float>* s) {
                     if (t.name == q) {
                       w->shape = {64, 32};
                       s->assign(static_cast<const float*>(t.data), static_cast<const float*>(t.data) + 64 * 32);
                     }
                     return true;
                   }),
       {"'" + q + "'", "expected shape [64, 64], found F32 [64, 32]"}},
      {"wrong dtype",
       broken_copy("dtype",
                   [&](const TensorView& t, TensorToWrite* w, std::vector<float>*) {
                     if (t.name == q) {
                       w->dtype = DType::kI8;
                       w->shape = {64, 64};
                     }
                     return true;
                   }),
       {"'" + q + "'", "found I8"}},
      {"NaN weight",
       broken_copy("nan",
                   [&](const TensorView& t, TensorToWrite*, std::vector<float>* s) {
                     if (t.name == q) {
                       s->assign(static_cast<const float*>(t.data), static_cast<const float*>(t.data) + t.numel());
                       (*s)[17] = std::nanf("");
                     }
                     return true;
                   }),
       {"'" + q + "'", "non-finite"}},
      {"config mismatch",
       broken_copy(
           "config", [](const TensorView&, TensorToWrite*, std::vector<float>*) { return true; },
           "\"num_attention_heads\": 4", "\"num_attention_heads\": 5"),
       {"config.json", "num_attention_heads × attention_head_dim = 80", "64 wide"}},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(load(c.dir, &err), nullptr) << c.name << " was accepted";
    for (const auto& part : c.expect) EXPECT_NE(err.find(part), std::string::npos) << c.name << ": " << err;
  }
  std::string err;
  EXPECT_EQ(Gr00tHead::load(fixture("fixture_small"), 7, kernels::Isa::kScalar, 20, 1, &err), nullptr);
  EXPECT_NE(err.find("embodiment id 7 outside the checkpoint's 2"), std::string::npos) << err;
}

TEST(Gr00tHead, CrossAttentionCacheFollowsTheVlSampleId) {
  std::string err;
  auto head = load(fixture("fixture_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  Inputs in = make_inputs(head->dims(), 20);
  const float d[3] = {0.1f, 0.0f, 0.2f};
  auto run_id = [&](std::uint64_t id) {
    Gr00tHeadInputs v = in.view(d);
    v.vl_sample_id = id;
    std::vector<float> out(static_cast<std::size_t>(head->dims().horizon) * head->dims().action_dim);
    const Status st = head->run(v, out.data(), nullptr);
    EXPECT_TRUE(st.is_ok()) << st.message();
    return out;
  };
  const auto first = run_id(5);
  std::mt19937 rng(99);
  std::normal_distribution<float> n(0, 1);
  for (float& x : in.vl) x = n(rng);  // new features under the same id: the cached K/V must be reused
  EXPECT_EQ(run_id(5), first);
  const auto fresh = run_id(6);
  EXPECT_NE(fresh, first);
  EXPECT_EQ(run_id(0), fresh) << "id 0 always recomputes, from the current features";
}

TEST(Gr00tHead, CachedCrossAttentionFollowsTheMasksUnderOneSampleId) {
  // The cached K/V hold only the rows a sample's masks attend, so a call with other masks under the same
  // id must compute them again: its chunk is the one a head with nothing cached gives for those masks.
  std::string err;
  for (const Precision prec : {Precision::kFp32, Precision::kInt8}) {  // int8: the quantised rows' ranges
    const Isa isa = kernels::detect_isa_support().best();
    auto head = Gr00tHead::load(fixture("fixture_small"), 1, isa, 20, 1, &err, prec);
    auto fresh = Gr00tHead::load(fixture("fixture_small"), 1, isa, 20, 1, &err, prec);
    ASSERT_NE(head, nullptr) << err;
    ASSERT_NE(fresh, nullptr) << err;
    Inputs in = make_inputs(head->dims(), 20);
    const float d[3] = {0.1f, 0.0f, 0.2f};
    auto run_on = [&](Gr00tHead& h, std::uint64_t id) {
      Gr00tHeadInputs v = in.view(d);
      v.vl_sample_id = id;
      std::vector<float> out(static_cast<std::size_t>(h.dims().horizon) * h.dims().action_dim);
      const Status st = h.run(v, out.data(), nullptr);
      EXPECT_TRUE(st.is_ok()) << st.message();
      return out;
    };
    const auto first = run_on(*head, 5);
    const std::vector<std::pair<const char*, std::function<void()>>> changes = {
        {"an image token turned text", [&] { in.img[3] = 0; }},
        {"a text token masked out", [&] { in.att[15] = 0; }},
        {"every image token masked out", [&] { std::fill(in.att.begin() + 2, in.att.begin() + 10, 0); }},
        {"every token masked out", [&] { std::fill(in.att.begin(), in.att.end(), 0); }},
    };
    for (const auto& [what, change] : changes) {
      change();
      const auto cached = run_on(*head, 5);
      EXPECT_EQ(cached, run_on(*fresh, 0)) << what;
      EXPECT_NE(cached, first) << what << ": the masks should change the chunk";
    }
  }
}

TEST(Gr00tHead, CountsItsDitParameters) {
  std::string err;
  auto head = load(fixture("fixture_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  // Counted independently of the head: every element of the checkpoint's DiT tensors (spec §4: the
  // timestep encoder, the blocks and the final layer, i.e. everything under action_head.model.).
  auto ck = Checkpoint::open(fixture("fixture_small"), &err);
  ASSERT_NE(ck, nullptr) << err;
  std::int64_t want = 0;
  int dit_tensors = 0;
  for (const TensorView* t : ck->tensors()) {
    if (t->name.rfind("action_head.model.", 0) == 0) {
      want += t->numel();
      ++dit_tensors;
    }
  }
  ASSERT_GT(dit_tensors, 4 * head->dims().layers) << "the fixture has no DiT tensors under action_head.model.";
  EXPECT_EQ(head->dit_parameters(), want);
  EXPECT_GT(head->weight_bytes(), static_cast<std::size_t>(want) * 4 / 2);
  EXPECT_GT(head->activation_bytes(), 0u);
}

TEST(Gr00tHead, CostCountsTheWorkOfEveryCallFromTheDims) {
  // The benchmark floor's numerator: recounted here from the dims, independently of the loaded linears.
  std::string err;
  for (const Precision prec : {Precision::kFp32, Precision::kInt8}) {
    auto head = Gr00tHead::load(fixture("fixture_small"), 1, kernels::detect_isa_support().best(), 20, 1, &err, prec);
    ASSERT_NE(head, nullptr) << err;
    const auto& d = head->dims();
    const double h = d.hidden, H = d.horizon, T = 1.0 + d.horizon, L = 20;
    double per_step = H * (d.action_dim * h + 2 * h * h + h * h);  // action encoder
    for (int i = 0; i < d.layers; ++i) {
      const double keys = i % 2 == 0 ? L : T;
      per_step += h * 2 * h + 2 * T * h * h + 2 * T * h * d.ffn + 2 * T * keys * h;  // AdaLN, q+o, FFN, attention
      if (i % 2 == 1) per_step += 2 * T * h * h;                                     // self-attention K/V
    }
    per_step += h * 2 * h + H * h * d.out_dim + H * (d.out_dim * d.decoder_hidden + d.decoder_hidden * d.action_dim);
    const double once =
        d.state_dim * d.state_hidden + d.state_hidden * h + 3.0 * d.spatial_hidden + d.spatial_hidden * h;
    const double cross_kv =
        (d.layers / 2) * 2 * L * d.vl_width * h;  // NOLINT(bugprone-integer-division): half the blocks, whole
    const Gr00tHeadCost warm = head->cost(20, true), cold = head->cost(20, false);
    EXPECT_DOUBLE_EQ(warm.int8_macs + warm.fp32_macs, d.num_steps * per_step + once);
    EXPECT_DOUBLE_EQ(cold.int8_macs + cold.fp32_macs, d.num_steps * per_step + once + cross_kv);
    // Text blocks (every fourth, from the first) attend 12 keys and image blocks 8: their attention and
    // their K/V rows count those alone.
    double masked = 0;
    for (int i = 0; i < d.layers; i += 2) {
      const double keys = i % 4 == 0 ? 12 : 8;
      masked += d.num_steps * 2 * T * (L - keys) * h + 2 * (L - keys) * d.vl_width * h;
    }
    const Gr00tHeadCost split = head->cost(20, false, 12, 8);
    EXPECT_DOUBLE_EQ(split.int8_macs + split.fp32_macs, d.num_steps * per_step + once + cross_kv - masked);
    if (prec == Precision::kFp32) {
      EXPECT_EQ(cold.int8_macs, 0.0);
    } else {
      EXPECT_GT(cold.int8_macs, cold.fp32_macs);  // the token linears dominate and run in int8
    }
    // Every DiT linear is streamed once per step (the AdaLN regressions once per call, all steps at
    // once); the cold call also reads the cross K/V weights once.
    EXPECT_GT(warm.weight_bytes, d.num_steps * static_cast<double>(head->weight_bytes()) * 0.5);
    EXPECT_GT(cold.weight_bytes, warm.weight_bytes);
  }
}

TEST(Gr00tHead, SpatialEmbeddingAloneIsTheMlpRunFeedsTheConditioning) {
  // z(d) through the public entry equals z(d) as the chunk sees it: a zero second layer gives z = 0 (and
  // the chunk of the head without spatial path), a random one a z that moves with d.
  std::string err;
  auto head = load(fixture("fixture_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  auto zero = load(fixture("fixture_zero_fc2"), &err);
  ASSERT_NE(zero, nullptr) << err;
  auto none = load(fixture("fixture_no_spatial"), &err);
  ASSERT_NE(none, nullptr) << err;
  const float d1[3] = {0.3f, -0.2f, 0.1f}, d2[3] = {-0.1f, 0.2f, 0.05f};
  std::vector<float> z1(head->dims().hidden), z2(head->dims().hidden), z0(zero->dims().hidden);
  ASSERT_EQ(head->spatial_embedding(d1, z1.data(), nullptr), z1.size());
  ASSERT_EQ(head->spatial_embedding(d2, z2.data(), nullptr), z2.size());
  ASSERT_EQ(zero->spatial_embedding(d1, z0.data(), nullptr), z0.size());
  EXPECT_NE(z1, z2);
  for (const float v : z0) EXPECT_EQ(v, 0.0f) << "fc2 is zero: only its bias (zero) remains";
  EXPECT_EQ(none->spatial_embedding(d1, z0.data(), nullptr), 0u);
}

// Rewrites a device model with `edit` applied to its tensors and `meta_edit` to its metadata.
std::string edited_device_model(const std::string& src, const std::string& name,
                                const std::function<bool(const TensorView&, TensorToWrite*)>& edit,
                                const std::function<void(std::string*)>& meta_edit) {
  std::string err;
  auto f = SafetensorsFile::open(src, &err);
  EXPECT_NE(f, nullptr) << err;
  std::vector<TensorToWrite> out;
  for (const TensorView& t : f->tensors()) {
    TensorToWrite w{t.name, t.dtype, t.shape, t.data};
    if (edit(t, &w)) out.push_back(w);
  }
  static const float extra_value[2] = {1.0f, 2.0f};
  if (name == "extra") out.push_back({"action_head.unexpected", DType::kF32, {2}, extra_value});
  std::string meta = f->metadata().at("pointact");
  meta_edit(&meta);
  std::string dst = ::testing::TempDir() + "pointact_dm_" + name + ".safetensors";
  EXPECT_EQ(write_safetensors(dst, out, {{"pointact", meta}}), "");
  return dst;
}

TEST(Gr00tHead, DeviceModelsAreValidatedAgainstTheirMetadata) {
  const std::string model = ::testing::TempDir() + "pointact_dm_good.safetensors";
  std::string report, err;
  ASSERT_TRUE(convert_to(fixture("fixture_small"), "libero_panda", Precision::kInt8, "", model, &report, &err)) << err;
  EXPECT_NE(report.find("attn1.to_q"), std::string::npos) << "per-tensor quantisation error is reported";
  auto good = Gr00tHead::load(model, -1, kernels::detect_isa_support().best(), 20, 1, &err, Precision::kInt8);
  ASSERT_NE(good, nullptr) << err;
  EXPECT_EQ(good->dims().layers, 4);
  EXPECT_EQ(Gr00tHead::load(model, 0, kernels::Isa::kScalar, 20, 1, &err), nullptr);
  EXPECT_NE(err.find("converted for embodiment 1, asked for 0"), std::string::npos) << err;

  const std::string q = "action_head.model.transformer_blocks.1.ff.net.0.proj.qweight";
  auto keep = [](const TensorView&, TensorToWrite*) { return true; };
  auto same = [](std::string*) {};
  struct Case {
    const char* what;
    std::string path;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"missing tensor",
       edited_device_model(
           model, "missing", [&](const TensorView& t, TensorToWrite*) { return t.name != q; }, same),
       "'" + q + "' (int8) or 'action_head.model.transformer_blocks.1.ff.net.0.proj.weight' (fp32) is missing"},
      {"extra tensor",
       edited_device_model(
           model, "extra", [&](const TensorView&, TensorToWrite*) { return true; }, same),
       "'action_head.unexpected' is not part of the model"},
      {"metadata disagrees",
       edited_device_model(model, "meta", keep,
                           [](std::string* m) {
                             const auto at = m->find("\"ffn\":256");
                             ASSERT_NE(at, std::string::npos);
                             m->replace(at, 9, "\"ffn\":512");
                           }),
       "expected shape [512], found F32 [256]"},
      {"negative horizon",
       edited_device_model(model, "horizon", keep,
                           [](std::string* m) {
                             const auto at = m->find("\"horizon\":6");
                             ASSERT_NE(at, std::string::npos);
                             m->replace(at, 11, "\"horizon\":-1");
                           }),
       "horizon = -1 outside [1, 63]"},
      {"absurd step count",
       edited_device_model(model, "steps", keep,
                           [](std::string* m) {
                             const auto at = m->find("\"num_steps\":4");
                             ASSERT_NE(at, std::string::npos);
                             m->replace(at, 13, "\"num_steps\":1000000000");
                           }),
       "num_steps = 1000000000 outside [1, 1000]"},
      {"wrong format",
       edited_device_model(model, "format", keep,
                           [](std::string* m) {
                             const auto at = m->find("\"format_version\":1");
                             m->replace(at, 18, "\"format_version\":7");
                           }),
       "not a format-1 pointact device model"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(Gr00tHead::load(c.path, -1, kernels::Isa::kScalar, 20, 1, &err, Precision::kInt8), nullptr) << c.what;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.what << ": " << err;
  }
  // Truncated: the container itself refuses it, naming the file.
  std::ifstream in(model, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = ::testing::TempDir() + "pointact_dm_cut.safetensors";
  std::ofstream(cut, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  EXPECT_EQ(Gr00tHead::load(cut, -1, kernels::Isa::kScalar, 20, 1, &err), nullptr);
  EXPECT_NE(err.find("truncated"), std::string::npos) << err;
  // An unknown embodiment tag is refused with the known ones listed.
  EXPECT_FALSE(convert_to(fixture("fixture_small"), "franka", Precision::kInt8, "", model + ".x", &report, &err));
  EXPECT_NE(err.find("no embodiment 'franka' (known: "), std::string::npos) << err;
}

TEST(Gr00tHead, ParityToolOutputEqualsTheInProcessChunkBitForBit) {
  const char* tool = POINTACT_CONVERT_PATH;  // the pointact-convert binary of this build
  const std::string inputs = fixture("fixture_small") + "/inputs.safetensors";
  const std::string out = ::testing::TempDir() + "pointact_parity_out.safetensors";
  for (const char* precision : {"fp32", "int8"}) {
    const std::string cmd = std::string(tool) + " run --checkpoint " + fixture("fixture_small") +
                            " --embodiment 1 --threads 2 --precision " + precision + " --inputs " + inputs + " --out " +
                            out + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::string err;
    auto tool_out = SafetensorsFile::open(out, &err);
    ASSERT_NE(tool_out, nullptr) << err;
    auto in = SafetensorsFile::open(inputs, &err);
    ASSERT_NE(in, nullptr) << err;
    auto head = Gr00tHead::load(fixture("fixture_small"), 1, kernels::choose_isa_from_env().isa,
                                static_cast<int>(in->find("vl_features")->shape[0]), 2, &err,
                                std::string(precision) == "int8" ? Precision::kInt8 : Precision::kFp32);
    ASSERT_NE(head, nullptr) << err;
    const int L = static_cast<int>(in->find("vl_features")->shape[0]);
    std::vector<std::uint8_t> img(L), att(L);
    for (int i = 0; i < L; ++i) {
      img[i] = static_cast<const std::int8_t*>(in->find("image_mask")->data)[i] != 0;
      att[i] = static_cast<const std::int8_t*>(in->find("attention_mask")->data)[i] != 0;
    }
    Gr00tHeadInputs hin;
    hin.state = static_cast<const float*>(in->find("state")->data);
    hin.vl = static_cast<const float*>(in->find("vl_features")->data);
    hin.num_vl = L;
    hin.image_mask = img.data();
    hin.attention_mask = att.data();
    hin.noise = static_cast<const float*>(in->find("noise")->data);
    hin.displacement_m = static_cast<const float*>(in->find("displacement")->data);
    std::vector<float> chunk(static_cast<std::size_t>(head->dims().horizon) * head->dims().action_dim);
    kernels::ThreadPool pool(2);
    const Status st = head->run(hin, chunk.data(), &pool);
    ASSERT_TRUE(st.is_ok()) << st.message();
    const TensorView* t = tool_out->find("action_chunk");
    ASSERT_NE(t, nullptr);
    ASSERT_EQ(t->bytes, chunk.size() * sizeof(float));
    EXPECT_EQ(std::memcmp(t->data, chunk.data(), t->bytes), 0) << precision;
  }
}

TEST(Gr00tHead, InjectionPointsFollowTheMetadata) {
  const std::string model = ::testing::TempDir() + "pointact_dm_inj.safetensors";
  std::string report, err;
  ASSERT_TRUE(convert_to(fixture("fixture_small"), "1", Precision::kFp32, "", model, &report, &err)) << err;
  auto keep = [](const TensorView&, TensorToWrite*) { return true; };
  auto set_injection = [](const std::string& list) {
    return [list](std::string* m) {
      const std::string from = "\"injection\":[\"all_blocks\",\"final_layer\"]";
      const auto at = m->find(from);
      ASSERT_NE(at, std::string::npos);
      m->replace(at, from.size(), "\"injection\":" + list);
    };
  };
  const Isa isa = kernels::detect_isa_support().best();
  auto run_model = [&](const std::string& path, const float* d) {
    auto head = Gr00tHead::load(path, -1, isa, 20, 1, &err);
    EXPECT_NE(head, nullptr) << err;
    const Inputs in = make_inputs(head->dims(), 20);
    return run(*head, in, d);
  };
  const float d[3] = {0.2f, -0.1f, 0.3f};
  const auto all = run_model(model, d);
  const auto none = run_model(edited_device_model(model, "inj_none", keep, set_injection("[]")), d);
  const auto block0 = run_model(edited_device_model(model, "inj_b0", keep, set_injection("[\"block:0\"]")), d);
  const auto no_d = run_model(model, nullptr);
  EXPECT_EQ(none, no_d) << "no consumer: the spatial MLP must have no effect";
  EXPECT_NE(block0, all);
  EXPECT_NE(block0, none);
  EXPECT_EQ(Gr00tHead::load(edited_device_model(model, "inj_bad", keep, set_injection("[\"block:99\"]")), -1, isa, 20,
                            1, &err),
            nullptr);
  EXPECT_NE(err.find("injection entry 'block:99'"), std::string::npos) << err;
}

TEST(Gr00tHead, SpatialMlpCanComeFromASeparateFile) {
  // fixture_no_spatial has fixture_small's weights without the spatial MLP (same seed): adding the MLP
  // from a separate file must reproduce fixture_small exactly.
  std::string err;
  auto src = SafetensorsFile::open(fixture("fixture_small") + "/model.safetensors", &err);
  ASSERT_NE(src, nullptr) << err;
  std::vector<TensorToWrite> mlp;
  for (const TensorView& t : src->tensors()) {
    if (t.name.find("spatial_mlp") != std::string::npos) mlp.push_back({t.name, t.dtype, t.shape, t.data});
  }
  ASSERT_EQ(mlp.size(), 4u);
  const std::string mlp_file = ::testing::TempDir() + "pointact_spatial_mlp.safetensors";
  ASSERT_EQ(write_safetensors(mlp_file, mlp, {}), "");
  const std::string a = ::testing::TempDir() + "pointact_dm_with_mlp.safetensors";
  const std::string b = ::testing::TempDir() + "pointact_dm_sep_mlp.safetensors";
  std::string report;
  ASSERT_TRUE(convert_to(fixture("fixture_small"), "1", Precision::kFp32, "", a, &report, &err)) << err;
  ASSERT_TRUE(convert_to(fixture("fixture_no_spatial"), "1", Precision::kFp32, mlp_file, b, &report, &err)) << err;
  const Isa isa = kernels::detect_isa_support().best();
  auto ha = Gr00tHead::load(a, -1, isa, 20, 1, &err);
  auto hb = Gr00tHead::load(b, -1, isa, 20, 1, &err);
  ASSERT_NE(ha, nullptr);
  ASSERT_NE(hb, nullptr) << err;
  const Inputs in = make_inputs(ha->dims(), 20);
  const float d[3] = {0.05f, 0.1f, -0.2f};
  EXPECT_EQ(run(*ha, in, d), run(*hb, in, d));
}

TEST(Gr00tHead, FewerVlTokensThanCapacityAndPoolLimits) {
  std::string err;
  auto big = Gr00tHead::load(fixture("fixture_small"), 1, kernels::detect_isa_support().best(), 30, 2, &err);
  auto exact = Gr00tHead::load(fixture("fixture_small"), 1, kernels::detect_isa_support().best(), 12, 2, &err);
  ASSERT_NE(big, nullptr) << err;
  ASSERT_NE(exact, nullptr) << err;
  const Inputs in = make_inputs(big->dims(), 12);
  const float d[3] = {0.1f, 0.2f, 0.3f};
  EXPECT_EQ(run(*big, in, d), run(*exact, in, d)) << "capacity must not change the result";
  kernels::ThreadPool pool3(3);
  std::vector<float> out(static_cast<std::size_t>(big->dims().horizon) * big->dims().action_dim);
  const Status st = big->run(in.view(d), out.data(), &pool3);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("thread pool of 3 larger than the 2 threads"), std::string::npos)
      << st.message();
}

TEST(Gr00tHead, ProfiledRunsAreTheRunAndCountWhatCostCounts) {
  // run_profiled() is run() with clocks: the same chunk to the bit, on one thread and on two (the row-split
  // norms and the batched AdaLN regressions give every thread count the same bits), and the work it
  // attributes to its parts adds up to what cost() counts for the same call.
  std::string err;
  for (const Precision prec : {Precision::kFp32, Precision::kInt8}) {
    auto head = Gr00tHead::load(fixture("fixture_small"), 1, kernels::detect_isa_support().best(), 20, 2, &err, prec);
    ASSERT_NE(head, nullptr) << err;
    const Inputs in = make_inputs(head->dims(), 20);
    const float d[3] = {0.1f, -0.2f, 0.3f};
    const std::vector<float> want = run(*head, in, d);
    kernels::ThreadPool pool2(2);
    std::vector<float> two(want.size()), profiled(want.size());
    ASSERT_TRUE(head->run(in.view(d), two.data(), &pool2).is_ok());
    EXPECT_EQ(std::memcmp(two.data(), want.data(), sizeof(float) * want.size()), 0) << "2 threads differ from 1";
    Gr00tHeadProfile prof;
    ASSERT_TRUE(head->run_profiled(in.view(d), profiled.data(), &pool2, &prof).is_ok());
    EXPECT_EQ(std::memcmp(profiled.data(), want.data(), sizeof(float) * want.size()), 0) << "the profiled run differs";
    EXPECT_EQ(prof.runs, 1);
    int image_keys = 0;  // every token attended: the rest are the text keys
    for (const std::uint8_t i : in.img) image_keys += i != 0 ? 1 : 0;
    // Sample id 0: the K/V are computed on every call, each cross block's for its own keys alone.
    const Gr00tHeadCost cost = head->cost(20, false, 20 - image_keys, image_keys);
    const Gr00tHeadCost sum = profile_work(prof);
    double part_ns = 0;
    for (const Gr00tHeadProfile::Part& p : prof.parts) {
      part_ns += p.ns;
      EXPECT_GE(p.ns, 0.0);
    }
    // Field by field: each part's floor (pointact-bench head --profile) takes its work as cost() counts it.
    EXPECT_DOUBLE_EQ(sum.int8_macs, cost.int8_macs);
    EXPECT_DOUBLE_EQ(sum.fp32_macs, cost.fp32_macs);
    EXPECT_DOUBLE_EQ(sum.weight_bytes, cost.weight_bytes);
    EXPECT_DOUBLE_EQ(sum.kv_bytes, cost.kv_bytes);
    if (prec == Precision::kInt8) {
      EXPECT_GT(prof.parts[static_cast<int>(HeadPart::kFfn)].work.int8_macs, 0.0) << "the feed-forward is W8A8";
      EXPECT_GT(prof.parts[static_cast<int>(HeadPart::kAttention)].work.kv_bytes, 0.0);
    }
    EXPECT_LE(part_ns, prof.total_ns);
    const auto& dims = head->dims();
    EXPECT_EQ(prof.parts[static_cast<int>(HeadPart::kAdaLn)].calls, dims.layers + 1) << "one pass per regression";
    EXPECT_EQ(prof.parts[static_cast<int>(HeadPart::kAttention)].calls, dims.layers * dims.num_steps);
    EXPECT_EQ(prof.parts[static_cast<int>(HeadPart::kSpatial)].calls, 2);
  }
}

TEST(Gr00tHead, Int8OnTwoThreadsGivesTheBitsOfOneOnEveryIsa) {
  // On a pool the feed-forward pair runs as one job with ff2 split along k (kernels::qffn) wherever both of
  // its GEMMs give every thread panels: with this fixture's hidden width of 64, on every ISA whose int8
  // panels are narrower than 64 columns. (3 threads and uneven splits: tests/kernels/qffn_test.cpp.)
  const kernels::IsaSupport isas = kernels::detect_isa_support();
  for (int i = 0; i < isas.count; ++i) {
    std::string err;
    auto head = Gr00tHead::load(fixture("fixture_small"), 1, isas.levels[i], 20, 2, &err, Precision::kInt8);
    ASSERT_NE(head, nullptr) << err;
    const Inputs in = make_inputs(head->dims(), 20);
    const float d[3] = {0.2f, -0.1f, 0.15f};
    const std::vector<float> want = run(*head, in, d);
    kernels::ThreadPool pool(2);
    std::vector<float> got(want.size());
    ASSERT_TRUE(head->run(in.view(d), got.data(), &pool).is_ok());
    EXPECT_EQ(std::memcmp(got.data(), want.data(), sizeof(float) * want.size()), 0)
        << kernels::isa_name(isas.levels[i]) << ": 2 threads differ from 1";
  }
}

TEST(Gr00tHead, InputsBeyondCapacityAreRefused) {
  std::string err;
  auto head = load(fixture("fixture_small"), &err);
  ASSERT_NE(head, nullptr) << err;
  const Inputs in = make_inputs(head->dims(), 21);
  std::vector<float> out(static_cast<std::size_t>(head->dims().horizon) * head->dims().action_dim);
  const Status st = head->run(in.view(nullptr), out.data(), nullptr);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("VL token count 21 outside [1, 20]"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace pointact::models
