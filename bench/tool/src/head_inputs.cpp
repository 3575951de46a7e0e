#include "head_inputs.h"

#include <random>

#include "pointact/kernels/ops.h"
#include "pointact/models/safetensors.h"

namespace pointact::bench {

models::Gr00tHeadInputs HeadInputs::view(std::uint64_t vl_sample_id) const {
  models::Gr00tHeadInputs v;
  v.state = state.data();
  v.vl = vl.data();
  v.num_vl = num_vl;
  v.image_mask = image_mask.data();
  v.attention_mask = attention_mask.data();
  v.noise = noise.data();
  v.displacement_m = displacement_m;
  v.vl_sample_id = vl_sample_id;
  return v;
}

HeadInputs make_head_inputs(const models::Gr00tHeadDims& d, int num_vl, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  HeadInputs in;
  in.num_vl = num_vl;
  in.state.assign(static_cast<std::size_t>(d.state_dim), 0.0f);
  for (int i = 0; i < d.state_dim && i < 8; ++i) in.state[i] = uniform(rng);  // 8-D robot state, zero-padded
  in.vl.resize(static_cast<std::size_t>(num_vl) * d.vl_width);
  for (float& x : in.vl) x = normal(rng);
  in.noise.resize(static_cast<std::size_t>(d.horizon) * d.action_dim);
  for (float& x : in.noise) x = normal(rng);
  in.image_mask.assign(static_cast<std::size_t>(num_vl), 0);
  in.attention_mask.assign(static_cast<std::size_t>(num_vl), 1);
  for (int i = 0; i < num_vl * 5 / 8; ++i) in.image_mask[i] = 1;
  return in;
}

std::string save_head_inputs(const std::string& path, const HeadInputs& in, const models::Gr00tHeadDims& d) {
  std::vector<std::int8_t> im(in.image_mask.begin(), in.image_mask.end());
  std::vector<std::int8_t> am(in.attention_mask.begin(), in.attention_mask.end());
  return models::write_safetensors(path,
                                   {{"state", models::DType::kF32, {d.state_dim}, in.state.data()},
                                    {"vl_features", models::DType::kF32, {in.num_vl, d.vl_width}, in.vl.data()},
                                    {"image_mask", models::DType::kI8, {in.num_vl}, im.data()},
                                    {"attention_mask", models::DType::kI8, {in.num_vl}, am.data()},
                                    {"noise", models::DType::kF32, {d.horizon, d.action_dim}, in.noise.data()},
                                    {"displacement", models::DType::kF32, {3}, in.displacement_m}},
                                   {});
}

models::Pi05HeadInputs Pi05Inputs::view(std::uint64_t sample_id) const {
  models::Pi05HeadInputs in;
  in.prefix.k = k.data();
  in.prefix.v = v.data();
  in.prefix.type = models::KvType::kBF16;
  in.prefix.num_tokens = static_cast<int>(valid.size());
  in.prefix.valid = valid.data();
  in.prefix.sample_id = sample_id;
  in.noise = noise.data();
  in.displacement_m = displacement_m;
  return in;
}

Pi05Inputs make_pi05_inputs(const models::Pi05HeadDims& d, int tokens, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Pi05Inputs in;
  const std::size_t n = static_cast<std::size_t>(d.depth) * tokens * d.kv_heads * d.head_dim;
  std::vector<float> f(n);
  for (auto* dst : {&in.k, &in.v}) {
    for (float& x : f) x = normal(rng);
    dst->resize(n);
    kernels::f32_to_bf16(f.data(), dst->data(), n);
  }
  in.valid.assign(static_cast<std::size_t>(tokens), 1);
  for (int t = tokens - tokens / 16; t < tokens; ++t) in.valid[static_cast<std::size_t>(t)] = 0;
  in.noise.resize(static_cast<std::size_t>(d.horizon) * d.action_dim);
  for (float& x : in.noise) x = normal(rng);
  return in;
}

std::string save_pi05_inputs(const std::string& path, const Pi05Inputs& in, const models::Pi05HeadDims& d) {
  const auto tokens = static_cast<std::int64_t>(in.valid.size());
  const std::int64_t kvw = static_cast<std::int64_t>(d.kv_heads) * d.head_dim;
  std::vector<std::int8_t> valid(in.valid.begin(), in.valid.end());
  return models::write_safetensors(path,
                                   {{"prefix_k", models::DType::kBF16, {d.depth, tokens, kvw}, in.k.data()},
                                    {"prefix_v", models::DType::kBF16, {d.depth, tokens, kvw}, in.v.data()},
                                    {"prefix_valid", models::DType::kI8, {tokens}, valid.data()},
                                    {"noise", models::DType::kF32, {d.horizon, d.action_dim}, in.noise.data()},
                                    {"displacement", models::DType::kF32, {3}, in.displacement_m}},
                                   {});
}

}  // namespace pointact::bench
