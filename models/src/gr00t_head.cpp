#include "pointact/models/gr00t_head.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/wgemm.h"

namespace pointact::models {
namespace {

using kernels::Activation;

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
using AlignedBytes = std::unique_ptr<unsigned char, FreeDeleter>;

AlignedBytes aligned_bytes(std::size_t n) {
  auto* p = static_cast<unsigned char*>(std::aligned_alloc(64, (n + 63) / 64 * 64 + 64));
  std::memset(p, 0, (n + 63) / 64 * 64 + 64);
  return AlignedBytes(p);
}

// A view of arena floats that reads like the std::vector it replaces.
struct FloatSpan {
  float* ptr = nullptr;
  std::size_t n = 0;
  float* data() const { return ptr; }
  std::size_t size() const { return n; }
  float* begin() const { return ptr; }
  float* end() const { return ptr + n; }
  float& operator[](std::size_t i) const { return ptr[i]; }
};

// Plans every activation buffer of the head into one 64-byte aligned arena: add() while sizing, then
// commit() hands out the addresses. Nothing is allocated after load (TFLM-style plan → commit → run).
struct ArenaPlan {
  struct Entry {
    FloatSpan* span;
    void** raw;
    std::size_t bytes, offset;
  };
  std::vector<Entry> entries;
  std::size_t bytes = 0;
  void reserve(std::size_t n, FloatSpan* span, void** raw) {
    entries.push_back({span, raw, n, bytes});
    bytes += (n + 63) / 64 * 64;
  }
  void add(FloatSpan* span, std::size_t floats) {
    span->n = floats;
    reserve(floats * sizeof(float), span, nullptr);
  }
  void add_bytes(void** raw, std::size_t n) { reserve(n, nullptr, raw); }
  void commit(unsigned char* base) const {
    for (const Entry& e : entries) {
      if (e.span != nullptr) e.span->ptr = reinterpret_cast<float*>(base + e.offset);
      if (e.raw != nullptr) *e.raw = base + e.offset;
    }
  }
};

// A packed linear layer y = x · Wᵀ + b, W canonical [out, in], in one of three numeric forms.
enum class Kind { kF32, kW8A8, kInt8WeightOnly };
struct Linear {
  Kind kind = Kind::kF32;
  kernels::PackedSWeights w;
  kernels::PackedQWeights qw;
  kernels::PackedWWeights ww;
  AlignedBytes storage;
  int in = 0, out = 0;
};

// Symmetric per-output-channel int8: scale = max|w_row| / 127 (the converter's scheme, kernels.md §3).
void quantize_per_channel(const std::vector<float>& w, int out, int in, std::vector<std::int8_t>* q,
                          std::vector<float>* scale) {
  q->resize(static_cast<std::size_t>(out) * in);
  scale->resize(out);
  for (int o = 0; o < out; ++o) {
    float amax = 0;
    for (int i = 0; i < in; ++i) amax = std::max(amax, std::fabs(w[static_cast<std::size_t>(o) * in + i]));
    (*scale)[o] = amax / 127.0f;
    const float inv = amax > 0 ? 127.0f / amax : 0.0f;
    for (int i = 0; i < in; ++i) {
      const float v = std::nearbyint(w[static_cast<std::size_t>(o) * in + i] * inv);
      (*q)[static_cast<std::size_t>(o) * in + i] = static_cast<std::int8_t>(std::clamp(v, -127.0f, 127.0f));
    }
  }
}

bool apply(const Linear& l, const float* x, int m, int ldx, float* y, int ldy, Activation act, void* qws,
           kernels::ThreadPool* pool) {
  switch (l.kind) {
    case Kind::kF32: return kernels::sgemm(x, m, ldx, l.w, y, ldy, act, pool);
    case Kind::kW8A8: return kernels::qlinear(x, m, ldx, l.qw, y, ldy, act, qws, pool);
    case Kind::kInt8WeightOnly: return kernels::wgemm(x, m, ldx, l.ww, y, ldy, act, pool);
  }
  return false;
}

std::string shape_str(const std::vector<std::int64_t>& s) {
  std::string r = "[";
  for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

// Reads checkpoint tensors as fp32, checking shapes; the first failure is kept in `error`.
struct Loader {
  const Checkpoint& ck;
  std::string error;

  const TensorView* get(const std::string& name, const std::vector<std::int64_t>& shape) {
    if (!error.empty()) return nullptr;
    const TensorView* t = ck.find(name);
    if (t == nullptr) {
      error = "tensor '" + name + "' is missing (expected " + shape_str(shape) + ")";
      return nullptr;
    }
    if (t->shape != shape) {
      error = "tensor '" + name + "': expected shape " + shape_str(shape) + ", found " + t->describe();
      return nullptr;
    }
    if (t->dtype == DType::kI8) {
      error = "tensor '" + name + "': expected F32, BF16 or F16 weights, found I8 (a quantised device model?)";
      return nullptr;
    }
    return t;
  }

  // Element `index` … `index + count` of a tensor, converted to fp32.
  std::vector<float> floats(const TensorView* t, std::size_t index, std::size_t count) {
    std::vector<float> out(count);
    if (t == nullptr) return out;
    switch (t->dtype) {
      case DType::kF32: std::memcpy(out.data(), static_cast<const float*>(t->data) + index, 4 * count); break;
      case DType::kBF16:
        kernels::bf16_to_f32(static_cast<const std::uint16_t*>(t->data) + index, out.data(), count);
        break;
      case DType::kF16:
        kernels::f16_to_f32(static_cast<const std::uint16_t*>(t->data) + index, out.data(), count);
        break;
      case DType::kI8: break;
    }
    for (float v : out) {
      if (!std::isfinite(v)) {
        error = "tensor '" + t->name + "' holds a non-finite value (NaN or infinity)";
        break;
      }
    }
    return out;
  }

  std::vector<float> vec(const std::string& name, std::int64_t n) { return floats(get(name, {n}), 0, n); }

  Linear pack(kernels::Isa isa, const std::vector<float>& w_out_in, const std::vector<float>& bias, int out, int in,
              Kind kind) {
    Linear l;
    l.in = in;
    l.out = out;
    l.kind = kind;
    if (kind == Kind::kF32) {
      l.storage = aligned_bytes(kernels::packed_sweights_bytes(isa, out, in));
      l.w = kernels::pack_sweights(isa, w_out_in.data(), bias.data(), out, in, l.storage.get());
      return l;
    }
    std::vector<std::int8_t> q;
    std::vector<float> scale;
    quantize_per_channel(w_out_in, out, in, &q, &scale);
    if (kind == Kind::kW8A8) {
      l.storage = aligned_bytes(kernels::packed_qweights_bytes(isa, out, in));
      l.qw = kernels::pack_qweights(isa, q.data(), scale.data(), bias.data(), out, in, l.storage.get());
    } else {
      l.storage = aligned_bytes(kernels::packed_wweights_bytes(isa, out, in));
      l.ww = kernels::pack_wweights(isa, q.data(), scale.data(), bias.data(), out, in, l.storage.get());
    }
    return l;
  }

  // nn.Linear: prefix.weight [out, in], prefix.bias [out].
  Linear linear(kernels::Isa isa, const std::string& prefix, int out, int in, Kind kind = Kind::kF32) {
    const TensorView* w = get(prefix + ".weight", {out, in});
    const std::vector<float> wf = floats(w, 0, static_cast<std::size_t>(out) * in);
    const std::vector<float> b = vec(prefix + ".bias", out);
    return pack(isa, wf, b, out, in, kind);
  }

  // CategorySpecificLinear: prefix.W [E, in, out], prefix.b [E, out]; slice `eid`, transpose to [out, in].
  Linear category(kernels::Isa isa, const std::string& prefix, int E, int eid, int in, int out,
                  Kind kind = Kind::kF32) {
    const TensorView* w = get(prefix + ".W", {E, in, out});
    const TensorView* b = get(prefix + ".b", {E, out});
    const std::vector<float> slice = floats(w, static_cast<std::size_t>(eid) * in * out, static_cast<std::size_t>(in) * out);
    std::vector<float> t(static_cast<std::size_t>(out) * in);
    for (int i = 0; i < in; ++i) {
      for (int o = 0; o < out; ++o) t[static_cast<std::size_t>(o) * in + i] = slice[static_cast<std::size_t>(i) * out + o];
    }
    return pack(isa, t, floats(b, static_cast<std::size_t>(eid) * out, out), out, in, kind);
  }
};

}  // namespace

struct Gr00tHead::Impl {
  Gr00tHeadDims d;
  std::vector<float> vlln_w, vlln_b, pos_emb;
  Linear state1, state2, act1, act2, act3, t1, t2, proj_out_1, proj_out_2, dec1, dec2, sp1, sp2;
  struct Block {
    Linear ada, q, k, v, o, ff0, ff2;
    bool cross = false;
    int mask_kind = 0;  // 0 self; 1 text (¬image ∧ attn); 2 image (image ∧ attn)
  };
  std::vector<Block> blocks;
  // Buffers, sized at load.
  FloatSpan vl, state_feat, temb, cond, silu_cond, mod, x, a, catbuf, h, z, hn, q, kv_k, kv_v, attn, tmp, ff,
      y, dec_h, vel, scratch, proj, tau, spatial_h, zspatial;
  std::vector<FloatSpan> cross_k, cross_v;  // per cross block, [max_vl][hidden]
  std::uint8_t* mask_text = nullptr;
  std::uint8_t* mask_image = nullptr;
  void* qws_ptr = nullptr;  // W8A8 activation quantisation + int32 scratch
  struct Qws {
    void* p;
    void* get() const { return p; }
  } qws{nullptr};
  AlignedBytes arena;
  std::size_t arena_bytes = 0;
  std::uint64_t cached_vl_sample = 0;  // 0: nothing cached
  int cached_num_vl = 0;
  std::int64_t dit_params = 0;
  std::size_t weight_bytes = 0;
};

Gr00tHead::~Gr00tHead() = default;

std::unique_ptr<Gr00tHead> Gr00tHead::load(const std::string& dir, int embodiment, kernels::Isa isa, int max_vl_tokens,
                                           int threads, std::string* error, Precision precision) {
  auto ck = Checkpoint::open(dir, error);
  if (!ck) return nullptr;
  YAML::Node cfg;
  const std::string cfg_path = dir + "/config.json";
  try {
    cfg = YAML::LoadFile(cfg_path);
  } catch (const YAML::Exception& e) {
    *error = cfg_path + ": " + e.what();
    return nullptr;
  }
  Gr00tHeadDims d;
  try {
    d.horizon = cfg["action_horizon"].as<int>();
    d.state_dim = cfg["max_state_dim"].as<int>();
    d.action_dim = cfg["max_action_dim"].as<int>();
    d.num_steps = cfg["num_inference_timesteps"].as<int>();
    d.num_buckets = cfg["num_timestep_buckets"].as<int>();
    d.heads = cfg["diffusion_model_cfg"]["num_attention_heads"].as<int>();
    d.head_dim = cfg["diffusion_model_cfg"]["attention_head_dim"].as<int>();
  } catch (const YAML::Exception& e) {
    *error = cfg_path + ": missing or malformed field (" + e.what() + ")";
    return nullptr;
  }
  const std::string P = "action_head.";
  auto shape_of = [&](const std::string& name, std::size_t dim) -> int {
    const TensorView* t = ck->find(name);
    return (t != nullptr && t->shape.size() > dim) ? static_cast<int>(t->shape[dim]) : -1;
  };
  d.hidden = shape_of(P + "position_embedding.weight", 1);
  d.vl_width = shape_of(P + "vlln.weight", 0);
  d.ffn = shape_of(P + "model.transformer_blocks.0.ff.net.0.proj.weight", 0);
  d.out_dim = shape_of(P + "model.proj_out_2.weight", 0);
  d.state_hidden = shape_of(P + "state_encoder.layer1.W", 2);
  d.decoder_hidden = shape_of(P + "action_decoder.layer1.W", 2);
  d.timestep_in = shape_of(P + "model.timestep_encoder.timestep_embedder.linear_1.weight", 1);
  d.spatial_hidden = ck->find(P + "spatial_mlp.fc1.weight") != nullptr ? shape_of(P + "spatial_mlp.fc1.weight", 0) : 0;
  const int E = shape_of(P + "state_encoder.layer1.W", 0);
  while (ck->find(P + "model.transformer_blocks." + std::to_string(d.layers) + ".norm1.linear.weight") != nullptr) {
    ++d.layers;
  }
  d.max_vl_tokens = max_vl_tokens;
  if (d.hidden <= 0 || d.vl_width <= 0 || d.ffn <= 0 || d.out_dim <= 0 || d.state_hidden <= 0 ||
      d.decoder_hidden <= 0 || d.timestep_in <= 0 || E <= 0 || d.layers == 0) {
    *error = dir + ": not a GR00T N1.6 head (position_embedding, vlln, transformer_blocks.0, proj_out_2, state_encoder, "
             "action_decoder or timestep_encoder tensors missing)";
    return nullptr;
  }
  if (d.heads * d.head_dim != d.hidden) {
    *error = cfg_path + ": num_attention_heads × attention_head_dim = " + std::to_string(d.heads * d.head_dim) +
             " but the DiT is " + std::to_string(d.hidden) + " wide";
    return nullptr;
  }
  if (embodiment < 0 || embodiment >= E) {
    *error = "embodiment id " + std::to_string(embodiment) + " outside the checkpoint's " + std::to_string(E);
    return nullptr;
  }
  if (d.horizon + 1 > kernels::kMaxAttentionQueries || max_vl_tokens > kernels::kMaxAttentionKeys || max_vl_tokens < 1) {
    *error = "horizon + 1 must be ≤ " + std::to_string(kernels::kMaxAttentionQueries) + " and VL tokens in [1, " +
             std::to_string(kernels::kMaxAttentionKeys) + "]";
    return nullptr;
  }

  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.d = d;
  Loader L{*ck, {}};
  const int hd = d.hidden;
  m.vlln_w = L.vec(P + "vlln.weight", d.vl_width);
  m.vlln_b = L.vec(P + "vlln.bias", d.vl_width);
  const TensorView* pos = L.get(P + "position_embedding.weight", {shape_of(P + "position_embedding.weight", 0), hd});
  if (pos != nullptr && pos->shape[0] < d.horizon) L.error = "position_embedding has fewer rows than the horizon";
  m.pos_emb = L.floats(pos, 0, static_cast<std::size_t>(d.horizon) * hd);
  m.state1 = L.category(isa, P + "state_encoder.layer1", E, embodiment, d.state_dim, d.state_hidden);
  m.state2 = L.category(isa, P + "state_encoder.layer2", E, embodiment, d.state_hidden, hd);
  m.act1 = L.category(isa, P + "action_encoder.W1", E, embodiment, d.action_dim, hd);
  // int8: the DiT's and action encoder's token linears are W8A8; the M = 1 AdaLN regressions are int8
  // weight-only (fp32 activations); timestep encoder, final projection, small MLPs stay fp32 (DESIGN §6).
  const bool q8 = precision == Precision::kInt8;
  const Kind w8a8 = q8 ? Kind::kW8A8 : Kind::kF32;
  const Kind wonly = q8 ? Kind::kInt8WeightOnly : Kind::kF32;
  m.act2 = L.category(isa, P + "action_encoder.W2", E, embodiment, 2 * hd, hd, w8a8);
  m.act3 = L.category(isa, P + "action_encoder.W3", E, embodiment, hd, hd, w8a8);
  const std::string te = P + "model.timestep_encoder.timestep_embedder.";
  m.t1 = L.linear(isa, te + "linear_1", hd, d.timestep_in);
  m.t2 = L.linear(isa, te + "linear_2", hd, hd);
  for (int i = 0; i < d.layers; ++i) {
    const std::string b = P + "model.transformer_blocks." + std::to_string(i) + ".";
    Impl::Block blk;
    blk.cross = i % 2 == 0;
    blk.mask_kind = blk.cross ? (i % 4 == 0 ? 1 : 2) : 0;
    const int kv_in = blk.cross ? d.vl_width : hd;
    blk.ada = L.linear(isa, b + "norm1.linear", 2 * hd, hd, wonly);
    blk.q = L.linear(isa, b + "attn1.to_q", hd, hd, w8a8);
    blk.k = L.linear(isa, b + "attn1.to_k", hd, kv_in, w8a8);
    blk.v = L.linear(isa, b + "attn1.to_v", hd, kv_in, w8a8);
    blk.o = L.linear(isa, b + "attn1.to_out.0", hd, hd, w8a8);
    blk.ff0 = L.linear(isa, b + "ff.net.0.proj", d.ffn, hd, w8a8);
    blk.ff2 = L.linear(isa, b + "ff.net.2", hd, d.ffn, w8a8);
    m.blocks.push_back(std::move(blk));
  }
  m.proj_out_1 = L.linear(isa, P + "model.proj_out_1", 2 * hd, hd, wonly);
  m.proj_out_2 = L.linear(isa, P + "model.proj_out_2", d.out_dim, hd);
  m.dec1 = L.category(isa, P + "action_decoder.layer1", E, embodiment, d.out_dim, d.decoder_hidden);
  m.dec2 = L.category(isa, P + "action_decoder.layer2", E, embodiment, d.decoder_hidden, d.action_dim);
  if (d.spatial_hidden > 0) {
    m.sp1 = L.linear(isa, P + "spatial_mlp.fc1", d.spatial_hidden, 3);
    m.sp2 = L.linear(isa, P + "spatial_mlp.fc2", hd, d.spatial_hidden);
  }
  if (!L.error.empty()) {
    *error = dir + ": " + L.error;
    return nullptr;
  }
  const int T = 1 + d.horizon, H = d.horizon, V = max_vl_tokens;
  ArenaPlan plan;
  auto buf = [&plan](FloatSpan& v, std::size_t n) { plan.add(&v, n); };
  buf(m.vl, static_cast<std::size_t>(V) * d.vl_width);
  buf(m.state_feat, hd);
  buf(m.temb, hd);
  buf(m.cond, hd);
  buf(m.silu_cond, hd);
  buf(m.mod, 2 * hd);
  buf(m.x, static_cast<std::size_t>(H) * d.action_dim);
  buf(m.a, static_cast<std::size_t>(H) * hd);
  buf(m.catbuf, static_cast<std::size_t>(H) * 2 * hd);
  buf(m.h, std::max<std::size_t>(static_cast<std::size_t>(H) * hd, std::max(d.state_hidden, hd)));
  buf(m.z, static_cast<std::size_t>(T) * hd);
  buf(m.hn, static_cast<std::size_t>(T) * hd);
  buf(m.q, static_cast<std::size_t>(T) * hd);
  buf(m.kv_k, static_cast<std::size_t>(T) * hd);
  buf(m.kv_v, static_cast<std::size_t>(T) * hd);
  buf(m.attn, static_cast<std::size_t>(T) * hd);
  buf(m.tmp, static_cast<std::size_t>(T) * hd);
  buf(m.ff, static_cast<std::size_t>(T) * d.ffn);
  buf(m.y, static_cast<std::size_t>(T) * d.out_dim);
  buf(m.dec_h, static_cast<std::size_t>(H) * d.decoder_hidden);
  buf(m.vel, static_cast<std::size_t>(H) * d.action_dim);
  buf(m.scratch, static_cast<std::size_t>(T) * (V > T ? V : T) * (threads < 1 ? 1 : threads));
  buf(m.proj, d.timestep_in);
  buf(m.tau, hd);
  buf(m.spatial_h, d.spatial_hidden > 0 ? d.spatial_hidden : 1);
  buf(m.zspatial, hd);
  int num_cross = 0;
  for (const auto& blk : m.blocks) num_cross += blk.cross ? 1 : 0;
  m.cross_k.resize(num_cross);
  m.cross_v.resize(num_cross);
  for (int c = 0; c < num_cross; ++c) {
    buf(m.cross_k[c], static_cast<std::size_t>(V) * hd);
    buf(m.cross_v[c], static_cast<std::size_t>(V) * hd);
  }
  const int max_rows = std::max(T, V), max_k = std::max({d.ffn, d.vl_width, 2 * hd});
  plan.add_bytes(&m.qws_ptr, kernels::qlinear_workspace_bytes(max_rows, max_k, threads < 1 ? 1 : threads));
  plan.add_bytes(reinterpret_cast<void**>(&m.mask_text), static_cast<std::size_t>(V));
  plan.add_bytes(reinterpret_cast<void**>(&m.mask_image), static_cast<std::size_t>(V));
  m.arena_bytes = plan.bytes;
  m.arena = aligned_bytes(plan.bytes);
  plan.commit(m.arena.get());
  m.qws.p = m.qws_ptr;
  // Parameter count of the DiT as the spec counts it (timestep encoder, blocks, final layer).
  auto lin_params = [](const Linear& l) { return static_cast<std::int64_t>(l.out) * l.in + l.out; };
  m.dit_params = lin_params(m.t1) + lin_params(m.t2) + lin_params(m.proj_out_1) + lin_params(m.proj_out_2);
  for (const auto& blk : m.blocks) {
    for (const Linear* l : {&blk.ada, &blk.q, &blk.k, &blk.v, &blk.o, &blk.ff0, &blk.ff2}) m.dit_params += lin_params(*l);
  }
  auto packed = [&](const Linear& l) -> std::size_t {
    switch (l.kind) {
      case Kind::kF32: return kernels::packed_sweights_bytes(isa, l.out, l.in);
      case Kind::kW8A8: return kernels::packed_qweights_bytes(isa, l.out, l.in);
      case Kind::kInt8WeightOnly: return kernels::packed_wweights_bytes(isa, l.out, l.in);
    }
    return 0;
  };
  for (const Linear* l : {&m.state1, &m.state2, &m.act1, &m.act2, &m.act3, &m.t1, &m.t2, &m.proj_out_1, &m.proj_out_2,
                          &m.dec1, &m.dec2, &m.sp1, &m.sp2}) {
    if (l->out > 0) m.weight_bytes += packed(*l);
  }
  for (const auto& blk : m.blocks) {
    for (const Linear* l : {&blk.ada, &blk.q, &blk.k, &blk.v, &blk.o, &blk.ff0, &blk.ff2}) m.weight_bytes += packed(*l);
  }
  std::unique_ptr<Gr00tHead> head(new Gr00tHead());
  head->dims_ = d;
  head->impl_ = std::move(impl);
  return head;
}

bool Gr00tHead::run(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool, std::string* error) {
  Impl& m = *impl_;
  const Gr00tHeadDims& d = m.d;
  if (in.num_vl < 1 || in.num_vl > d.max_vl_tokens) {
    *error = "VL token count " + std::to_string(in.num_vl) + " outside [1, " + std::to_string(d.max_vl_tokens) + "]";
    return false;
  }
  if (pool != nullptr && static_cast<std::size_t>(pool->size()) * (1 + d.horizon) *
                                 std::max(in.num_vl, 1 + d.horizon) > m.scratch.size()) {
    *error = "thread pool larger than the head was loaded for";
    return false;
  }
  const int hd = d.hidden, H = d.horizon, T = 1 + H, Lv = in.num_vl;
  bool ok = true;  // every kernel call must accept its operands (they were all packed for one ISA)

  // Once per VL sample: vlln and the cross-attention K/V (constant across the Euler steps and across ticks
  // until the backbone sends a new sample). Once per call: masks, state token, the spatial embedding.
  const bool new_vl = in.vl_sample_id == 0 || in.vl_sample_id != m.cached_vl_sample || in.num_vl != m.cached_num_vl;
  if (new_vl) {
    kernels::layer_norm(in.vl, Lv, d.vl_width, d.vl_width, m.vlln_w.data(), m.vlln_b.data(), 1e-5f, m.vl.data(),
                        d.vl_width);
  }
  for (int t = 0; t < Lv; ++t) {
    const bool att = in.attention_mask[t] != 0, img = in.image_mask[t] != 0;
    m.mask_text[t] = (!img && att) ? 1 : 0;
    m.mask_image[t] = (img && att) ? 1 : 0;
  }
  ok &= apply(m.state1, in.state, 1, d.state_dim, m.h.data(), d.state_hidden, Activation::kRelu, m.qws.get(), pool);
  ok &= apply(m.state2, m.h.data(), 1, d.state_hidden, m.state_feat.data(), hd, Activation::kNone, m.qws.get(), pool);
  if (new_vl) {
    int c = 0;
    for (const auto& blk : m.blocks) {
      if (!blk.cross) continue;
      ok &= apply(blk.k, m.vl.data(), Lv, d.vl_width, m.cross_k[c].data(), hd, Activation::kNone, m.qws.get(), pool);
      ok &= apply(blk.v, m.vl.data(), Lv, d.vl_width, m.cross_v[c].data(), hd, Activation::kNone, m.qws.get(), pool);
      ++c;
    }
    m.cached_vl_sample = in.vl_sample_id;
    m.cached_num_vl = Lv;
  }
  std::fill(m.zspatial.begin(), m.zspatial.end(), 0.0f);
  if (in.displacement_m != nullptr && d.spatial_hidden > 0) {
    ok &= apply(m.sp1, in.displacement_m, 1, 3, m.spatial_h.data(), d.spatial_hidden, Activation::kRelu, m.qws.get(), pool);
    ok &= apply(m.sp2, m.spatial_h.data(), 1, d.spatial_hidden, m.zspatial.data(), hd, Activation::kNone, m.qws.get(), pool);
  }

  std::copy(in.noise, in.noise + static_cast<std::size_t>(H) * d.action_dim, m.x.begin());
  const float scale = 1.0f / std::sqrt(static_cast<float>(d.head_dim));
  for (int step = 0; step < d.num_steps; ++step) {
    const int bucket = static_cast<int>(static_cast<double>(step) / d.num_steps * d.num_buckets);
    const float tb = static_cast<float>(bucket);
    // Timestep embedding: diffusers Timesteps(flip_sin_to_cos, shift 1): [cos, sin], f_i = e^(−ln(1e4)·i/(half−1)).
    const int half_t = d.timestep_in / 2;
    for (int i = 0; i < half_t; ++i) {
      const float f = std::exp(-std::log(10000.0f) * static_cast<float>(i) / static_cast<float>(half_t - 1));
      m.proj[i] = std::cos(tb * f);
      m.proj[half_t + i] = std::sin(tb * f);
    }
    ok &= apply(m.t1, m.proj.data(), 1, d.timestep_in, m.h.data(), hd, Activation::kSilu, m.qws.get(), pool);
    ok &= apply(m.t2, m.h.data(), 1, hd, m.temb.data(), hd, Activation::kNone, m.qws.get(), pool);
    // The paper's injection: every AdaLN consumer regresses from cond = temb + z_spatial.
    for (int c = 0; c < hd; ++c) m.cond[c] = m.temb[c] + m.zspatial[c];
    std::copy(m.cond.begin(), m.cond.end(), m.silu_cond.begin());
    kernels::silu(m.silu_cond.data(), m.silu_cond.size());

    // Action encoder: W3(swish(W2([W1(x), τ]))) + pos; τ = [sin, cos], f_i = e^(−i·ln(1e4)/half).
    ok &= apply(m.act1, m.x.data(), H, d.action_dim, m.a.data(), hd, Activation::kNone, m.qws.get(), pool);
    const int half = hd / 2;
    for (int i = 0; i < half; ++i) {
      const float f = std::exp(-static_cast<float>(i) * std::log(10000.0f) / static_cast<float>(half));
      m.tau[i] = std::sin(tb * f);
      m.tau[half + i] = std::cos(tb * f);
    }
    for (int r = 0; r < H; ++r) {
      std::copy(m.a.begin() + static_cast<std::ptrdiff_t>(r) * hd, m.a.begin() + static_cast<std::ptrdiff_t>(r + 1) * hd,
                m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd);
      std::copy(m.tau.begin(), m.tau.end(), m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd + hd);
    }
    ok &= apply(m.act2, m.catbuf.data(), H, 2 * hd, m.h.data(), hd, Activation::kSilu, m.qws.get(), pool);
    float* af = m.z.data() + hd;  // action tokens follow the state token
    ok &= apply(m.act3, m.h.data(), H, hd, af, hd, Activation::kNone, m.qws.get(), pool);
    kernels::add_inplace(af, m.pos_emb.data(), static_cast<std::size_t>(H) * hd);
    std::copy(m.state_feat.begin(), m.state_feat.end(), m.z.begin());

    int cross_index = 0;
    for (const auto& blk : m.blocks) {
      ok &= apply(blk.ada, m.silu_cond.data(), 1, hd, m.mod.data(), 2 * hd, Activation::kNone, m.qws.get(), pool);
      // Blocks: scale = e[:hidden], shift = e[hidden:].
      kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-5f, m.hn.data(), hd);
      kernels::adaln_modulate(m.hn.data(), T, hd, hd, m.mod.data(), m.mod.data() + hd);
      ok &= apply(blk.q, m.hn.data(), T, hd, m.q.data(), hd, Activation::kNone, m.qws.get(), pool);
      kernels::AttentionShape shape{T, T, d.heads, d.head_dim, hd, hd, hd, hd};
      const float* kk = m.kv_k.data();
      const float* vv = m.kv_v.data();
      const std::uint8_t* mask = nullptr;
      if (blk.cross) {
        shape.num_keys = Lv;
        kk = m.cross_k[cross_index].data();
        vv = m.cross_v[cross_index].data();
        mask = blk.mask_kind == 1 ? m.mask_text : m.mask_image;
        ++cross_index;
      } else {
        ok &= apply(blk.k, m.hn.data(), T, hd, m.kv_k.data(), hd, Activation::kNone, m.qws.get(), pool);
        ok &= apply(blk.v, m.hn.data(), T, hd, m.kv_v.data(), hd, Activation::kNone, m.qws.get(), pool);
      }
      if (!kernels::attention(shape, m.q.data(), kk, vv, mask, scale, m.attn.data(), m.scratch.data(), pool)) {
        *error = "attention shape out of range";
        return false;
      }
      ok &= apply(blk.o, m.attn.data(), T, hd, m.tmp.data(), hd, Activation::kNone, m.qws.get(), pool);
      kernels::add_inplace(m.z.data(), m.tmp.data(), static_cast<std::size_t>(T) * hd);
      kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-5f, m.hn.data(), hd);
      ok &= apply(blk.ff0, m.hn.data(), T, hd, m.ff.data(), d.ffn, Activation::kGeluTanh, m.qws.get(), pool);
      ok &= apply(blk.ff2, m.ff.data(), T, d.ffn, m.tmp.data(), hd, Activation::kNone, m.qws.get(), pool);
      kernels::add_inplace(m.z.data(), m.tmp.data(), static_cast<std::size_t>(T) * hd);
    }
    // Final layer: shift = e[:hidden], scale = e[hidden:] (the opposite order from the blocks).
    ok &= apply(m.proj_out_1, m.silu_cond.data(), 1, hd, m.mod.data(), 2 * hd, Activation::kNone, m.qws.get(), pool);
    kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-6f, m.hn.data(), hd);
    kernels::adaln_modulate(m.hn.data(), T, hd, hd, m.mod.data() + hd, m.mod.data());
    // Only the action tokens are decoded (per-token identical to decoding all T and keeping the last H).
    ok &= apply(m.proj_out_2, m.hn.data() + hd, H, hd, m.y.data(), d.out_dim, Activation::kNone, m.qws.get(), pool);
    ok &= apply(m.dec1, m.y.data(), H, d.out_dim, m.dec_h.data(), d.decoder_hidden, Activation::kRelu, m.qws.get(), pool);
    ok &= apply(m.dec2, m.dec_h.data(), H, d.decoder_hidden, m.vel.data(), d.action_dim, Activation::kNone, m.qws.get(), pool);
    const float dt = 1.0f / static_cast<float>(d.num_steps);
    for (std::size_t i = 0; i < m.x.size(); ++i) m.x[i] += dt * m.vel[i];
  }
  if (!ok) {
    m.cached_vl_sample = 0;
    *error = "a kernel refused its operands (weights packed for an ISA this build lacks?)";
    return false;
  }
  std::copy(m.x.begin(), m.x.end(), chunk);
  return true;
}

std::int64_t Gr00tHead::dit_parameters() const { return impl_->dit_params; }
std::size_t Gr00tHead::weight_bytes() const { return impl_->weight_bytes; }
std::size_t Gr00tHead::activation_bytes() const { return impl_->arena_bytes; }

}  // namespace pointact::models
