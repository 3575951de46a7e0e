#include "pointact/models/gr00t_head.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <set>

#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/wgemm.h"
#include "pointact/models/sha256.h"

namespace pointact::models {
namespace {

using kernels::Activation;

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
using AlignedBytes = std::unique_ptr<unsigned char, FreeDeleter>;

AlignedBytes aligned_bytes(std::size_t n) {
  auto* p = static_cast<unsigned char*>(std::aligned_alloc(64, (n + 63) / 64 * 64 + 64));
  if (p != nullptr) std::memset(p, 0, (n + 63) / 64 * 64 + 64);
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
  std::size_t packed_bytes = 0;  // what one application streams from memory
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

// Tensors recorded while converting, written as the device model.
struct Recorder {
  struct Owned {
    std::string name;
    DType dtype;
    std::vector<std::int64_t> shape;
    std::vector<unsigned char> bytes;
  };
  std::vector<Owned> tensors;
  std::vector<std::pair<std::string, double>> quant_error;  // relative Frobenius, per quantised linear
  template <class T>
  void add(const std::string& name, DType dtype, std::vector<std::int64_t> shape, const std::vector<T>& v) {
    Owned o{name, dtype, std::move(shape), {}};
    o.bytes.resize(v.size() * sizeof(T));
    std::memcpy(o.bytes.data(), v.data(), o.bytes.size());
    tensors.push_back(std::move(o));
  }
};

// Reads weights as fp32, checking names, shapes and dtypes; the first failure is kept in `error`.
// Two sources: a GR00T checkpoint (embodiment layers W[E, in, out]) or a pointact device model
// (`device`: every linear canonical [out, in] as `.weight` F32 or `.qweight` I8 + `.scale`).
struct Loader {
  const Checkpoint& ck;
  std::string error;
  bool device = false;
  Recorder* recorder = nullptr;
  std::set<std::string> used;

  const TensorView* get(const std::string& name, const std::vector<std::int64_t>& shape, bool int8 = false) {
    if (!error.empty()) return nullptr;
    const TensorView* t = ck.find(name);
    if (t == nullptr) {
      error = "tensor '" + name + "' is missing (expected " + shape_str(shape) + ")";
      return nullptr;
    }
    used.insert(name);
    if (t->shape != shape) {
      error = "tensor '" + name + "': expected shape " + shape_str(shape) + ", found " + t->describe();
      return nullptr;
    }
    if (int8 != (t->dtype == DType::kI8)) {
      error = "tensor '" + name + "': expected " + (int8 ? "I8" : "F32, BF16 or F16") + ", found " + t->describe();
      return nullptr;
    }
    return t;
  }

  // Element `index` … `index + count` of a tensor, converted to fp32.
  std::vector<float> floats(const TensorView* t, std::size_t index, std::size_t count) {
    if (t == nullptr || !error.empty()) return std::vector<float>();
    std::vector<float> out(count);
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

  std::vector<float> vec(const std::string& name, std::int64_t n) {
    std::vector<float> v = floats(get(name, {n}), 0, n);
    if (recorder != nullptr) recorder->add(name, DType::kF32, {n}, v);
    return v;
  }

  // Packs (and, converting, records) one linear from fp32 weights, quantising when `kind` asks for int8.
  Linear pack(kernels::Isa isa, const std::string& prefix, const std::vector<float>& w_out_in,
              const std::vector<float>& bias, int out, int in, Kind kind) {
    Linear l;
    if (!error.empty()) return l;  // the weights were not read: never pack from them
    l.in = in;
    l.out = out;
    l.kind = kind;
    if (kind == Kind::kF32) {
      l.storage = aligned_bytes(kernels::packed_sweights_bytes(isa, out, in));
      l.w = kernels::pack_sweights(isa, w_out_in.data(), bias.data(), out, in, l.storage.get());
      if (recorder != nullptr) {
        recorder->add(prefix + ".weight", DType::kF32, {out, in}, w_out_in);
        recorder->add(prefix + ".bias", DType::kF32, {out}, bias);
      }
      return l;
    }
    std::vector<std::int8_t> q;
    std::vector<float> scale;
    quantize_per_channel(w_out_in, out, in, &q, &scale);
    if (recorder != nullptr) {
      double num = 0, den = 0;
      for (int o = 0; o < out; ++o) {
        for (int i = 0; i < in; ++i) {
          const double w = w_out_in[static_cast<std::size_t>(o) * in + i];
          const double e = w - static_cast<double>(q[static_cast<std::size_t>(o) * in + i]) * scale[o];
          num += e * e;
          den += w * w;
        }
      }
      recorder->quant_error.emplace_back(prefix, den > 0 ? std::sqrt(num / den) : 0.0);
      recorder->add(prefix + ".qweight", DType::kI8, {out, in}, q);
      recorder->add(prefix + ".scale", DType::kF32, {out}, scale);
      recorder->add(prefix + ".bias", DType::kF32, {out}, bias);
    }
    return pack_int8(isa, q, scale, bias, out, in, kind);
  }

  static Linear pack_int8(kernels::Isa isa, const std::vector<std::int8_t>& q, const std::vector<float>& scale,
                          const std::vector<float>& bias, int out, int in, Kind kind) {
    Linear l;
    l.in = in;
    l.out = out;
    l.kind = kind;
    if (kind == Kind::kW8A8) {
      l.storage = aligned_bytes(kernels::packed_qweights_bytes(isa, out, in));
      l.qw = kernels::pack_qweights(isa, q.data(), scale.data(), bias.data(), out, in, l.storage.get());
    } else {
      l.storage = aligned_bytes(kernels::packed_wweights_bytes(isa, out, in));
      l.ww = kernels::pack_wweights(isa, q.data(), scale.data(), bias.data(), out, in, l.storage.get());
    }
    return l;
  }

  // A device model's linear: int8 as stored (no requantisation), dequantised for the fp32 path.
  Linear device_linear(kernels::Isa isa, const std::string& prefix, int out, int in, Kind kind) {
    if (error.empty() && ck.find(prefix + ".qweight") == nullptr && ck.find(prefix + ".weight") == nullptr) {
      error = "tensor '" + prefix + ".qweight' (int8) or '" + prefix + ".weight' (fp32) is missing (expected [" +
              std::to_string(out) + ", " + std::to_string(in) + "])";
      return Linear{};
    }
    const std::vector<float> bias = floats(get(prefix + ".bias", {out}), 0, out);
    if (!error.empty()) return Linear{};
    if (ck.find(prefix + ".qweight") == nullptr) {
      const TensorView* w = get(prefix + ".weight", {out, in});
      return pack(isa, prefix, floats(w, 0, static_cast<std::size_t>(out) * in), bias, out, in, kind);
    }
    const TensorView* qt = get(prefix + ".qweight", {out, in}, true);
    const std::vector<float> scale = floats(get(prefix + ".scale", {out}), 0, out);
    if (qt == nullptr || !error.empty()) return Linear{};
    const auto* qd = static_cast<const std::int8_t*>(qt->data);
    std::vector<std::int8_t> q(qd, qd + static_cast<std::size_t>(out) * in);
    if (kind != Kind::kF32) return pack_int8(isa, q, scale, bias, out, in, kind);
    std::vector<float> w(q.size());
    for (int o = 0; o < out; ++o) {
      for (int i = 0; i < in; ++i) w[static_cast<std::size_t>(o) * in + i] = q[static_cast<std::size_t>(o) * in + i] * scale[o];
    }
    return pack(isa, prefix, w, bias, out, in, Kind::kF32);
  }

  // nn.Linear: prefix.weight [out, in], prefix.bias [out].
  Linear linear(kernels::Isa isa, const std::string& prefix, int out, int in, Kind kind = Kind::kF32) {
    if (device) return device_linear(isa, prefix, out, in, kind);
    const TensorView* w = get(prefix + ".weight", {out, in});
    const std::vector<float> wf = floats(w, 0, static_cast<std::size_t>(out) * in);
    const std::vector<float> b = floats(get(prefix + ".bias", {out}), 0, out);
    if (!error.empty()) return Linear{};
    return pack(isa, prefix, wf, b, out, in, kind);
  }

  // CategorySpecificLinear: prefix.W [E, in, out], prefix.b [E, out]; slice `eid`, transpose to [out, in].
  // In a device model the slice is already stored as a canonical linear under the same prefix.
  Linear category(kernels::Isa isa, const std::string& prefix, int E, int eid, int in, int out,
                  Kind kind = Kind::kF32) {
    if (device) return device_linear(isa, prefix, out, in, kind);
    const TensorView* w = get(prefix + ".W", {E, in, out});
    const TensorView* b = get(prefix + ".b", {E, out});
    if (!error.empty()) return Linear{};
    const std::vector<float> slice = floats(w, static_cast<std::size_t>(eid) * in * out, static_cast<std::size_t>(in) * out);
    std::vector<float> t(static_cast<std::size_t>(out) * in);
    for (int i = 0; i < in; ++i) {
      for (int o = 0; o < out; ++o) t[static_cast<std::size_t>(o) * in + i] = slice[static_cast<std::size_t>(i) * out + o];
    }
    return pack(isa, prefix, t, floats(b, static_cast<std::size_t>(eid) * out, out), out, in, kind);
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
    bool spatial = true;  // this block's AdaLN regresses from temb + z_spatial (else from temb alone)
  };
  std::vector<Block> blocks;
  // Buffers, sized at load.
  FloatSpan vl, state_feat, cond, silu_cond, mod, x, a, catbuf, h, z, hn, q, kv_k, kv_v, attn, tmp, ff,
      y, dec_h, vel, scratch, proj, spatial_h, zspatial;
  std::vector<FloatSpan> cross_k, cross_v;  // per cross block, [max_vl][hidden]
  std::uint8_t* mask_text = nullptr;
  std::uint8_t* mask_image = nullptr;
  void* qws = nullptr;  // W8A8 activation quantisation + int32 scratch
  AlignedBytes arena;
  std::size_t arena_bytes = 0;
  bool final_spatial = true;  // the final layer's AdaLN takes z_spatial
  int threads = 1;             // the largest pool run() accepts (scratch is sized for it)
  kernels::Isa isa = kernels::Isa::kScalar;  // what the weights were packed for (and attention runs with)
  FloatSpan silu_temb;
  FloatSpan temb_steps, tau_steps;  // per Euler step, computed at load
  std::uint64_t cached_vl_sample = 0;  // 0: nothing cached
  int cached_num_vl = 0;
  std::int64_t dit_params = 0;
  std::size_t weight_bytes = 0;
};

Gr00tHead::~Gr00tHead() = default;

namespace {

// Re-emits a YAML/JSON node as compact JSON (numbers stay numbers, everything else is quoted).
std::string to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      std::string s = "{";
      bool first = true;
      for (const auto& kv : n) {
        s += (first ? "" : ",") + json_quote(kv.first.as<std::string>()) + ":" + to_json(kv.second);
        first = false;
      }
      return s + "}";
    }
    case YAML::NodeType::Sequence: {
      std::string s = "[";
      for (std::size_t i = 0; i < n.size(); ++i) s += (i ? "," : "") + to_json(n[i]);
      return s + "]";
    }
    case YAML::NodeType::Scalar: {
      // Only JSON's own number grammar passes unquoted (no nan, inf, hex or ".5"); true/false stay booleans.
      const std::string& t = n.Scalar();
      if (t == "true" || t == "false") return t;
      std::size_t i = 0;
      if (i < t.size() && t[i] == '-') ++i;
      const std::size_t int_start = i;
      while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
      bool number = i > int_start && !(t[int_start] == '0' && i - int_start > 1);
      if (number && i < t.size() && t[i] == '.') {
        const std::size_t f = ++i;
        while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
        number = i > f;
      }
      if (number && i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
        ++i;
        if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
        const std::size_t e = i;
        while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
        number = i > e;
      }
      return number && i == t.size() ? t : json_quote(t);
    }
    default: return "null";
  }
}

}  // namespace

struct Gr00tHead::LoadContext {
  Recorder* recorder = nullptr;     // converting: record every tensor for the device model
  std::string spatial_mlp_path;     // spatial MLP tensors from this file instead of the checkpoint
  int resolved_embodiment = -1;     // out: the embodiment the weights were sliced to
};

// Per-step constants (only num_steps distinct buckets): the timestep embedding and the action encoder's
// sinusoid, computed once at load so no tick pays for them.
bool compute_step_constants(Gr00tHead::Impl& m) {
  const Gr00tHeadDims& d = m.d;
  const int hd = d.hidden;
  kernels::ThreadPool* pool = nullptr;
  bool ok = true;
  for (int step = 0; step < d.num_steps; ++step) {
    const float tb = static_cast<float>(static_cast<int>(static_cast<double>(step) / d.num_steps * d.num_buckets));
    // diffusers Timesteps(flip_sin_to_cos, shift 1): [cos, sin], f_i = e^(−ln(1e4)·i/(half−1)).
    const int half_t = d.timestep_in / 2;
    for (int i = 0; i < half_t; ++i) {
      const float f = std::exp(-std::log(10000.0f) * static_cast<float>(i) / static_cast<float>(half_t - 1));
      m.proj[i] = std::cos(tb * f);
      m.proj[half_t + i] = std::sin(tb * f);
    }
    float* temb = m.temb_steps.data() + static_cast<std::size_t>(step) * hd;
    ok &= apply(m.t1, m.proj.data(), 1, d.timestep_in, m.h.data(), hd, Activation::kSilu, m.qws, pool);
    ok &= apply(m.t2, m.h.data(), 1, hd, temb, hd, Activation::kNone, m.qws, pool);
    // Action encoder τ = [sin, cos], f_i = e^(−i·ln(1e4)/half).
    float* tau = m.tau_steps.data() + static_cast<std::size_t>(step) * hd;
    const int half = hd / 2;
    for (int i = 0; i < half; ++i) {
      const float f = std::exp(-static_cast<float>(i) * std::log(10000.0f) / static_cast<float>(half));
      tau[i] = std::sin(tb * f);
      tau[half + i] = std::cos(tb * f);
    }
  }

  return ok;
}

std::unique_ptr<Gr00tHead> Gr00tHead::load(const std::string& dir, int embodiment, kernels::Isa isa, int max_vl_tokens,
                                           int threads, std::string* error, Precision precision) {
  LoadContext ctx;
  return load_impl(dir, embodiment, isa, max_vl_tokens, threads, error, precision, &ctx);
}

std::unique_ptr<Gr00tHead> Gr00tHead::load_impl(const std::string& dir, int embodiment, kernels::Isa isa,
                                                int max_vl_tokens, int threads, std::string* error, Precision precision,
                                                LoadContext* ctx) {
  auto ck = Checkpoint::open(dir, error);
  if (!ck) return nullptr;
  const std::string P = "action_head.";
  auto shape_of = [&](const std::string& name, std::size_t dim) -> int {
    const TensorView* t = ck->find(name);
    return (t != nullptr && t->shape.size() > dim) ? static_cast<int>(t->shape[dim]) : -1;
  };
  // A pointact device model carries its configuration in the safetensors metadata.
  const bool device = ck->shards().size() == 1 && ck->shards()[0]->metadata().count("pointact") != 0;
  Gr00tHeadDims d;
  int E = 0;
  std::string cfg_path = dir + "/config.json";
  std::vector<std::string> injection = {"all_blocks", "final_layer"};  // method.md §1.5 default
  if (device) {
    cfg_path = ck->shards()[0]->path() + " (metadata 'pointact')";
    try {
      const YAML::Node meta = YAML::Load(ck->shards()[0]->metadata().at("pointact"));
      if (meta["format"].as<std::string>() != "pointact-device-model" || meta["format_version"].as<int>() != 1) {
        *error = cfg_path + ": not a format-1 pointact device model";
        return nullptr;
      }
      if (meta["architecture"].as<std::string>() != "gr00t_n1.6") {
        *error = cfg_path + ": architecture '" + meta["architecture"].as<std::string>() + "' is not gr00t_n1.6";
        return nullptr;
      }
      const YAML::Node dm = meta["dims"];
      d.hidden = dm["hidden"].as<int>();
      d.heads = dm["heads"].as<int>();
      d.head_dim = dm["head_dim"].as<int>();
      d.ffn = dm["ffn"].as<int>();
      d.vl_width = dm["vl_width"].as<int>();
      d.layers = dm["layers"].as<int>();
      d.out_dim = dm["out_dim"].as<int>();
      d.state_dim = dm["state_dim"].as<int>();
      d.action_dim = dm["action_dim"].as<int>();
      d.state_hidden = dm["state_hidden"].as<int>();
      d.decoder_hidden = dm["decoder_hidden"].as<int>();
      d.timestep_in = dm["timestep_in"].as<int>();
      d.horizon = dm["horizon"].as<int>();
      d.num_steps = dm["num_steps"].as<int>();
      d.num_buckets = dm["num_buckets"].as<int>();
      d.spatial_hidden = meta["spatial_mlp"]["present"].as<bool>() ? meta["spatial_mlp"]["hidden"].as<int>() : 0;
      // Which AdaLN consumers receive cond = temb + z_spatial: "all_blocks", "block:<i>", "final_layer".
      injection.assign(1, "none");
      if (const YAML::Node inj = meta["spatial_mlp"]["injection"]; inj && inj.IsSequence()) {
        injection.clear();
        for (const auto& e : inj) injection.push_back(e.as<std::string>());
      }
      const int stored = meta["embodiment"]["id"].as<int>();
      if (embodiment >= 0 && embodiment != stored) {
        *error = cfg_path + ": converted for embodiment " + std::to_string(stored) + ", asked for " +
                 std::to_string(embodiment);
        return nullptr;
      }
      embodiment = stored;
      E = 1;
    } catch (const YAML::Exception& e) {
      *error = cfg_path + ": missing or malformed field (" + e.what() + ")";
      return nullptr;
    }
  } else {
    YAML::Node cfg;
    try {
      cfg = YAML::LoadFile(cfg_path);
    } catch (const YAML::Exception& e) {
      *error = cfg_path + ": " + e.what();
      return nullptr;
    }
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
    d.hidden = shape_of(P + "position_embedding.weight", 1);
    d.vl_width = shape_of(P + "vlln.weight", 0);
    d.ffn = shape_of(P + "model.transformer_blocks.0.ff.net.0.proj.weight", 0);
    d.out_dim = shape_of(P + "model.proj_out_2.weight", 0);
    d.state_hidden = shape_of(P + "state_encoder.layer1.W", 2);
    d.decoder_hidden = shape_of(P + "action_decoder.layer1.W", 2);
    d.timestep_in = shape_of(P + "model.timestep_encoder.timestep_embedder.linear_1.weight", 1);
    d.spatial_hidden = ck->find(P + "spatial_mlp.fc1.weight") != nullptr ? shape_of(P + "spatial_mlp.fc1.weight", 0) : 0;
    E = shape_of(P + "state_encoder.layer1.W", 0);
    while (ck->find(P + "model.transformer_blocks." + std::to_string(d.layers) + ".norm1.linear.weight") != nullptr) {
      ++d.layers;
    }
  }
  std::unique_ptr<Checkpoint> spatial_ck;
  if (!ctx->spatial_mlp_path.empty()) {
    spatial_ck = Checkpoint::open(ctx->spatial_mlp_path, error);
    if (!spatial_ck) return nullptr;
    const TensorView* fc1 = spatial_ck->find(P + "spatial_mlp.fc1.weight");
    if (fc1 == nullptr || fc1->shape.size() != 2) {
      *error = ctx->spatial_mlp_path + ": no tensor 'action_head.spatial_mlp.fc1.weight' [h, 3]";
      return nullptr;
    }
    d.spatial_hidden = static_cast<int>(fc1->shape[0]);
  }
  d.max_vl_tokens = max_vl_tokens;
  if (d.hidden <= 0 || d.vl_width <= 0 || d.ffn <= 0 || d.out_dim <= 0 || d.state_hidden <= 0 ||
      d.decoder_hidden <= 0 || d.timestep_in <= 0 || E <= 0 || d.layers == 0) {
    *error = dir + ": not a GR00T N1.6 head (position_embedding, vlln, transformer_blocks.0, proj_out_2, state_encoder, "
             "action_decoder or timestep_encoder tensors missing)";
    return nullptr;
  }
  {
    // Every dimension in a sane range before anything is sized from it: a bad config or metadata must be
    // refused, never turned into a huge or negative allocation.
    struct Range {
      const char* name;
      int value, lo, hi;
    };
    const Range ranges[] = {
        {"hidden", d.hidden, 2, 65536},           {"heads", d.heads, 1, 1024},
        {"head_dim", d.head_dim, 1, 4096},        {"ffn", d.ffn, 1, 262144},
        {"vl_width", d.vl_width, 1, 65536},       {"layers", d.layers, 1, 1024},
        {"out_dim", d.out_dim, 1, 65536},         {"state_dim", d.state_dim, 1, 4096},
        {"action_dim", d.action_dim, 1, 4096},    {"state_hidden", d.state_hidden, 1, 65536},
        {"decoder_hidden", d.decoder_hidden, 1, 65536}, {"timestep_in", d.timestep_in, 4, 65536},
        {"horizon", d.horizon, 1, kernels::kMaxAttentionQueries - 1}, {"num_buckets", d.num_buckets, 1, 1000000},
        {"num_steps", d.num_steps, 1, d.num_buckets > 0 ? d.num_buckets : 1},
        {"spatial_hidden", d.spatial_hidden, 0, 65536},
    };
    for (const Range& r : ranges) {
      if (r.value < r.lo || r.value > r.hi) {
        *error = cfg_path + ": " + r.name + " = " + std::to_string(r.value) + " outside [" + std::to_string(r.lo) +
                 ", " + std::to_string(r.hi) + "]";
        return nullptr;
      }
    }
    if (d.hidden % 2 != 0 || d.timestep_in % 2 != 0) {
      *error = cfg_path + ": hidden and timestep_in must be even (their sinusoids have two halves)";
      return nullptr;
    }
  }
  if (d.heads * d.head_dim != d.hidden) {
    *error = cfg_path + ": num_attention_heads × attention_head_dim = " + std::to_string(d.heads * d.head_dim) +
             " but the DiT is " + std::to_string(d.hidden) + " wide";
    return nullptr;
  }
  if (!device && (embodiment < 0 || embodiment >= E)) {
    *error = "embodiment id " + std::to_string(embodiment) + " outside the checkpoint's " + std::to_string(E) +
             " (a GR00T checkpoint holds all embodiments: choose one)";
    return nullptr;
  }
  if (d.horizon + 1 > kernels::kMaxAttentionQueries || max_vl_tokens > kernels::kMaxAttentionKeys || max_vl_tokens < 1) {
    *error = "horizon + 1 must be ≤ " + std::to_string(kernels::kMaxAttentionQueries) + " and VL tokens in [1, " +
             std::to_string(kernels::kMaxAttentionKeys) + "]";
    return nullptr;
  }
  ctx->resolved_embodiment = embodiment;
  const int eid = device ? 0 : embodiment;

  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.d = d;
  m.isa = isa;
  m.threads = threads < 1 ? 1 : threads;
  bool all_blocks = false;
  std::set<int> injected_blocks;
  m.final_spatial = false;
  for (const std::string& e : injection) {
    if (e == "all_blocks") {
      all_blocks = true;
    } else if (e == "final_layer") {
      m.final_spatial = true;
    } else if (e.rfind("block:", 0) == 0 && e.size() > 6 && e.size() <= 10 &&
               e.find_first_not_of("0123456789", 6) == std::string::npos && std::stoi(e.substr(6)) < d.layers) {
      injected_blocks.insert(std::stoi(e.substr(6)));
    } else if (e != "none") {
      *error = cfg_path + ": spatial_mlp.injection entry '" + e + "' is not all_blocks, final_layer or block:<0.." +
               std::to_string(d.layers - 1) + ">";
      return nullptr;
    }
  }
  Loader L{*ck, {}, device, ctx->recorder, {}};
  const int hd = d.hidden;
  m.vlln_w = L.vec(P + "vlln.weight", d.vl_width);
  m.vlln_b = L.vec(P + "vlln.bias", d.vl_width);
  const int pos_rows = device ? d.horizon : shape_of(P + "position_embedding.weight", 0);
  const TensorView* pos = L.get(P + "position_embedding.weight", {pos_rows, hd});
  if (pos != nullptr && pos->shape[0] < d.horizon) L.error = "position_embedding has fewer rows than the horizon";
  m.pos_emb = L.floats(pos, 0, static_cast<std::size_t>(d.horizon) * hd);  // empty once an error is set
  if (ctx->recorder != nullptr) ctx->recorder->add(P + "position_embedding.weight", DType::kF32, {d.horizon, hd}, m.pos_emb);
  m.state1 = L.category(isa, P + "state_encoder.layer1", E, eid, d.state_dim, d.state_hidden);
  m.state2 = L.category(isa, P + "state_encoder.layer2", E, eid, d.state_hidden, hd);
  m.act1 = L.category(isa, P + "action_encoder.W1", E, eid, d.action_dim, hd);
  // int8: the DiT's and action encoder's token linears are W8A8; the M = 1 AdaLN regressions are int8
  // weight-only (fp32 activations); timestep encoder, final projection, small MLPs stay fp32 (DESIGN §6).
  const bool q8 = precision == Precision::kInt8;
  const Kind w8a8 = q8 ? Kind::kW8A8 : Kind::kF32;
  const Kind wonly = q8 ? Kind::kInt8WeightOnly : Kind::kF32;
  m.act2 = L.category(isa, P + "action_encoder.W2", E, eid, 2 * hd, hd, w8a8);
  m.act3 = L.category(isa, P + "action_encoder.W3", E, eid, hd, hd, w8a8);
  const std::string te = P + "model.timestep_encoder.timestep_embedder.";
  m.t1 = L.linear(isa, te + "linear_1", hd, d.timestep_in);
  m.t2 = L.linear(isa, te + "linear_2", hd, hd);
  for (int i = 0; i < d.layers; ++i) {
    if (ctx->recorder != nullptr) {  // converting: a progress bar on stderr, one step per block
      const int filled = 32 * (i + 1) / d.layers;
      std::fprintf(stderr, "\r[%.*s%*s] block %d/%d", filled, "################################", 32 - filled, "", i + 1,
                   d.layers);
      if (i + 1 == d.layers) std::fprintf(stderr, "\n");
    }
    const std::string b = P + "model.transformer_blocks." + std::to_string(i) + ".";
    Impl::Block blk;
    blk.cross = i % 2 == 0;
    blk.mask_kind = blk.cross ? (i % 4 == 0 ? 1 : 2) : 0;
    blk.spatial = all_blocks || injected_blocks.count(i) != 0;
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
  m.dec1 = L.category(isa, P + "action_decoder.layer1", E, eid, d.out_dim, d.decoder_hidden);
  m.dec2 = L.category(isa, P + "action_decoder.layer2", E, eid, d.decoder_hidden, d.action_dim);
  if (d.spatial_hidden > 0) {
    Loader Ls{spatial_ck ? *spatial_ck : *ck, {}, device && !spatial_ck, ctx->recorder, {}};
    m.sp1 = Ls.linear(isa, P + "spatial_mlp.fc1", d.spatial_hidden, 3);
    m.sp2 = Ls.linear(isa, P + "spatial_mlp.fc2", hd, d.spatial_hidden);
    if (L.error.empty() && !Ls.error.empty()) L.error = (spatial_ck ? ctx->spatial_mlp_path + ": " : "") + Ls.error;
    if (!spatial_ck) L.used.insert(Ls.used.begin(), Ls.used.end());
  }
  if (L.error.empty() && device) {
    // Every tensor of a device model must be one the head consumed: anything else means the file and its
    // metadata disagree.
    for (const TensorView* t : ck->tensors()) {
      if (L.used.count(t->name) == 0) {
        L.error = "tensor '" + t->name + "' is not part of the model its metadata describes";
        break;
      }
    }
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
  buf(m.cond, hd);
  buf(m.silu_cond, hd);
  buf(m.silu_temb, hd);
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
  {
    kernels::AttentionShape widest{T, V > T ? V : T, d.heads, d.head_dim, hd, hd, hd, hd};
    buf(m.scratch, kernels::attention_scratch_floats(widest) * (threads < 1 ? 1 : threads));
  }
  buf(m.proj, d.timestep_in);
  buf(m.spatial_h, d.spatial_hidden > 0 ? d.spatial_hidden : 1);
  buf(m.zspatial, hd);
  buf(m.temb_steps, static_cast<std::size_t>(d.num_steps) * hd);
  buf(m.tau_steps, static_cast<std::size_t>(d.num_steps) * hd);
  int num_cross = 0;
  for (const auto& blk : m.blocks) num_cross += blk.cross ? 1 : 0;
  m.cross_k.resize(num_cross);
  m.cross_v.resize(num_cross);
  for (int c = 0; c < num_cross; ++c) {
    buf(m.cross_k[c], static_cast<std::size_t>(V) * hd);
    buf(m.cross_v[c], static_cast<std::size_t>(V) * hd);
  }
  const int max_rows = std::max(T, V), max_k = std::max({d.ffn, d.vl_width, 2 * hd});
  plan.add_bytes(&m.qws, kernels::qlinear_workspace_bytes(max_rows, max_k, threads < 1 ? 1 : threads));
  plan.add_bytes(reinterpret_cast<void**>(&m.mask_text), static_cast<std::size_t>(V));
  plan.add_bytes(reinterpret_cast<void**>(&m.mask_image), static_cast<std::size_t>(V));
  m.arena_bytes = plan.bytes;
  m.arena = aligned_bytes(plan.bytes);
  if (!m.arena) {
    *error = "cannot allocate the " + std::to_string(plan.bytes) + "-byte activation arena";
    return nullptr;
  }
  plan.commit(m.arena.get());
  if (!compute_step_constants(m)) {
    *error = dir + ": the timestep encoder could not run (weights packed for an ISA this build lacks?)";
    return nullptr;
  }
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
  for (Linear* l : {&m.state1, &m.state2, &m.act1, &m.act2, &m.act3, &m.t1, &m.t2, &m.proj_out_1, &m.proj_out_2,
                    &m.dec1, &m.dec2, &m.sp1, &m.sp2}) {
    if (l->out > 0) l->packed_bytes = packed(*l);
    m.weight_bytes += l->packed_bytes;
  }
  for (auto& blk : m.blocks) {
    for (Linear* l : {&blk.ada, &blk.q, &blk.k, &blk.v, &blk.o, &blk.ff0, &blk.ff2}) {
      l->packed_bytes = packed(*l);
      m.weight_bytes += l->packed_bytes;
    }
  }
  std::unique_ptr<Gr00tHead> head(new Gr00tHead());
  head->dims_ = d;
  head->impl_ = std::move(impl);
  return head;
}

Status Gr00tHead::run(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool) {
  Impl& m = *impl_;
  const Gr00tHeadDims& d = m.d;
  if (in.num_vl < 1 || in.num_vl > d.max_vl_tokens) {
    return Status::error(StatusCode::kInvalidArgument, "VL token count %d outside [1, %d]", in.num_vl,
                         d.max_vl_tokens);
  }
  if (pool != nullptr && pool->size() > m.threads) {
    return Status::error(StatusCode::kInvalidArgument, "thread pool of %d larger than the %d threads the head was loaded for",
                         pool->size(), m.threads);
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
  ok &= apply(m.state1, in.state, 1, d.state_dim, m.h.data(), d.state_hidden, Activation::kRelu, m.qws, pool);
  ok &= apply(m.state2, m.h.data(), 1, d.state_hidden, m.state_feat.data(), hd, Activation::kNone, m.qws, pool);
  if (new_vl) {
    int c = 0;
    for (const auto& blk : m.blocks) {
      if (!blk.cross) continue;
      ok &= apply(blk.k, m.vl.data(), Lv, d.vl_width, m.cross_k[c].data(), hd, Activation::kNone, m.qws, pool);
      ok &= apply(blk.v, m.vl.data(), Lv, d.vl_width, m.cross_v[c].data(), hd, Activation::kNone, m.qws, pool);
      ++c;
    }
    m.cached_vl_sample = in.vl_sample_id;
    m.cached_num_vl = Lv;
  }
  std::fill(m.zspatial.begin(), m.zspatial.end(), 0.0f);
  if (in.displacement_m != nullptr && d.spatial_hidden > 0) {
    ok &= apply(m.sp1, in.displacement_m, 1, 3, m.spatial_h.data(), d.spatial_hidden, Activation::kRelu, m.qws, pool);
    ok &= apply(m.sp2, m.spatial_h.data(), 1, d.spatial_hidden, m.zspatial.data(), hd, Activation::kNone, m.qws, pool);
  }

  std::copy(in.noise, in.noise + static_cast<std::size_t>(H) * d.action_dim, m.x.begin());
  const float scale = 1.0f / std::sqrt(static_cast<float>(d.head_dim));
  for (int step = 0; step < d.num_steps; ++step) {
    const float* temb = m.temb_steps.data() + static_cast<std::size_t>(step) * hd;
    const float* tau = m.tau_steps.data() + static_cast<std::size_t>(step) * hd;
    // The paper's injection: every AdaLN consumer regresses from cond = temb + z_spatial.
    for (int c = 0; c < hd; ++c) m.cond[c] = temb[c] + m.zspatial[c];
    std::copy(m.cond.begin(), m.cond.end(), m.silu_cond.begin());
    kernels::silu(m.silu_cond.data(), m.silu_cond.size());
    std::copy(temb, temb + hd, m.silu_temb.begin());  // for consumers the metadata leaves without injection
    kernels::silu(m.silu_temb.data(), m.silu_temb.size());

    // Action encoder: W3(swish(W2([W1(x), τ]))) + pos; τ = [sin, cos], f_i = e^(−i·ln(1e4)/half).
    ok &= apply(m.act1, m.x.data(), H, d.action_dim, m.a.data(), hd, Activation::kNone, m.qws, pool);
    for (int r = 0; r < H; ++r) {
      std::copy(m.a.begin() + static_cast<std::ptrdiff_t>(r) * hd, m.a.begin() + static_cast<std::ptrdiff_t>(r + 1) * hd,
                m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd);
      std::copy(tau, tau + hd, m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd + hd);
    }
    ok &= apply(m.act2, m.catbuf.data(), H, 2 * hd, m.h.data(), hd, Activation::kSilu, m.qws, pool);
    float* af = m.z.data() + hd;  // action tokens follow the state token
    ok &= apply(m.act3, m.h.data(), H, hd, af, hd, Activation::kNone, m.qws, pool);
    kernels::add_inplace(af, m.pos_emb.data(), static_cast<std::size_t>(H) * hd);
    std::copy(m.state_feat.begin(), m.state_feat.end(), m.z.begin());

    int cross_index = 0;
    for (const auto& blk : m.blocks) {
      ok &= apply(blk.ada, blk.spatial ? m.silu_cond.data() : m.silu_temb.data(), 1, hd, m.mod.data(), 2 * hd, Activation::kNone, m.qws, pool);
      // Blocks: scale = e[:hidden], shift = e[hidden:].
      kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-5f, m.hn.data(), hd);
      kernels::adaln_modulate(m.hn.data(), T, hd, hd, m.mod.data(), m.mod.data() + hd);
      ok &= apply(blk.q, m.hn.data(), T, hd, m.q.data(), hd, Activation::kNone, m.qws, pool);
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
        ok &= apply(blk.k, m.hn.data(), T, hd, m.kv_k.data(), hd, Activation::kNone, m.qws, pool);
        ok &= apply(blk.v, m.hn.data(), T, hd, m.kv_v.data(), hd, Activation::kNone, m.qws, pool);
      }
      if (!kernels::attention(shape, m.q.data(), kk, vv, mask, scale, m.attn.data(), m.scratch.data(), pool,
                              m.isa)) {
        return Status::error(StatusCode::kInternal, "attention shape out of range");
      }
      ok &= apply(blk.o, m.attn.data(), T, hd, m.tmp.data(), hd, Activation::kNone, m.qws, pool);
      kernels::add_inplace(m.z.data(), m.tmp.data(), static_cast<std::size_t>(T) * hd);
      kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-5f, m.hn.data(), hd);
      ok &= apply(blk.ff0, m.hn.data(), T, hd, m.ff.data(), d.ffn, Activation::kGeluTanh, m.qws, pool);
      ok &= apply(blk.ff2, m.ff.data(), T, d.ffn, m.tmp.data(), hd, Activation::kNone, m.qws, pool);
      kernels::add_inplace(m.z.data(), m.tmp.data(), static_cast<std::size_t>(T) * hd);
    }
    // Final layer: shift = e[:hidden], scale = e[hidden:] (the opposite order from the blocks).
    ok &= apply(m.proj_out_1, m.final_spatial ? m.silu_cond.data() : m.silu_temb.data(), 1, hd, m.mod.data(), 2 * hd, Activation::kNone, m.qws, pool);
    kernels::layer_norm(m.z.data(), T, hd, hd, nullptr, nullptr, 1e-6f, m.hn.data(), hd);
    kernels::adaln_modulate(m.hn.data(), T, hd, hd, m.mod.data() + hd, m.mod.data());
    // Only the action tokens are decoded (per-token identical to decoding all T and keeping the last H).
    ok &= apply(m.proj_out_2, m.hn.data() + hd, H, hd, m.y.data(), d.out_dim, Activation::kNone, m.qws, pool);
    ok &= apply(m.dec1, m.y.data(), H, d.out_dim, m.dec_h.data(), d.decoder_hidden, Activation::kRelu, m.qws, pool);
    ok &= apply(m.dec2, m.dec_h.data(), H, d.decoder_hidden, m.vel.data(), d.action_dim, Activation::kNone, m.qws, pool);
    const float dt = 1.0f / static_cast<float>(d.num_steps);
    for (std::size_t i = 0; i < m.x.size(); ++i) m.x[i] += dt * m.vel[i];
  }
  if (!ok) {
    m.cached_vl_sample = 0;
    return Status::error(StatusCode::kInternal,
                         "a kernel refused its operands (weights packed for an ISA this build lacks?)");
  }
  std::copy(m.x.begin(), m.x.end(), chunk);
  return Status::ok();
}

Gr00tHeadCost Gr00tHead::cost(int num_vl, bool vl_cached, int text_keys, int image_keys) const {
  // Mirrors run() call by call: what each linear multiplies, on which kind of unit, and the packed bytes
  // it streams once per application (weights are far larger than the caches, so each use reads them).
  const Impl& m = *impl_;
  const Gr00tHeadDims& d = m.d;
  const double H = d.horizon, T = 1.0 + d.horizon, hd = d.hidden;
  Gr00tHeadCost c;
  auto lin = [&c](const Linear& l, double rows) {
    if (l.out <= 0) return;
    const double macs = rows * l.in * l.out;
    (l.kind == Kind::kW8A8 ? c.int8_macs : c.fp32_macs) += macs;
    c.weight_bytes += static_cast<double>(l.packed_bytes);
  };
  lin(m.state1, 1);
  lin(m.state2, 1);
  lin(m.sp1, 1);
  lin(m.sp2, 1);
  if (!vl_cached) {
    for (const auto& blk : m.blocks) {
      if (!blk.cross) continue;
      lin(blk.k, num_vl);
      lin(blk.v, num_vl);
    }
  }
  for (int step = 0; step < d.num_steps; ++step) {
    lin(m.act1, H);
    lin(m.act2, H);
    lin(m.act3, H);
    for (const auto& blk : m.blocks) {
      lin(blk.ada, 1);
      lin(blk.q, T);
      if (!blk.cross) {
        lin(blk.k, T);
        lin(blk.v, T);
      }
      const int masked_keys = blk.mask_kind == 1 ? text_keys : image_keys;
      const double keys = blk.cross ? (masked_keys >= 0 ? masked_keys : num_vl) : T;
      c.fp32_macs += 2.0 * T * keys * hd;  // Q·Kᵀ and P·V over all heads
      lin(blk.o, T);
      lin(blk.ff0, T);
      lin(blk.ff2, T);
    }
    lin(m.proj_out_1, 1);
    lin(m.proj_out_2, H);
    lin(m.dec1, H);
    lin(m.dec2, H);
  }
  return c;
}

std::size_t Gr00tHead::spatial_embedding(const float* displacement_m, float* z, kernels::ThreadPool* pool) {
  Impl& m = *impl_;
  if (m.d.spatial_hidden <= 0) return 0;
  bool ok = apply(m.sp1, displacement_m, 1, 3, m.spatial_h.data(), m.d.spatial_hidden, Activation::kRelu, m.qws, pool);
  ok &= apply(m.sp2, m.spatial_h.data(), 1, m.d.spatial_hidden, z, m.d.hidden, Activation::kNone, m.qws, pool);
  return ok ? static_cast<std::size_t>(m.d.hidden) : 0;
}

std::int64_t Gr00tHead::dit_parameters() const { return impl_->dit_params; }
std::size_t Gr00tHead::weight_bytes() const { return impl_->weight_bytes; }
std::size_t Gr00tHead::activation_bytes() const { return impl_->arena_bytes; }

bool Gr00tHead::convert(const std::string& dir, const std::string& embodiment, Precision precision,
                        const std::string& spatial_mlp_path, const std::string& out_path, std::string* report,
                        std::string* error) {
  // Embodiment: a tag of embodiment_id.json, or a number.
  YAML::Node ids, stats;
  try {
    ids = YAML::LoadFile(dir + "/embodiment_id.json");
    stats = YAML::LoadFile(dir + "/statistics.json");
  } catch (const YAML::Exception& e) {
    *error = dir + ": embodiment_id.json or statistics.json unreadable: " + e.what();
    return false;
  }
  std::string tag;
  int id = -1;
  for (const auto& kv : ids) {
    if (kv.first.as<std::string>() == embodiment) {
      tag = embodiment;
      id = kv.second.as<int>();
    }
  }
  if (id < 0) {
    char* end = nullptr;
    const long v = std::strtol(embodiment.c_str(), &end, 10);
    if (embodiment.empty() || *end != '\0') {
      std::string known;
      for (const auto& kv : ids) known += (known.empty() ? "" : ", ") + kv.first.as<std::string>();
      *error = dir + "/embodiment_id.json: no embodiment '" + embodiment + "' (known: " + known + ")";
      return false;
    }
    id = static_cast<int>(v);
    for (const auto& kv : ids) {
      if (kv.second.as<int>() == id) tag = kv.first.as<std::string>();
    }
  }
  if (tag.empty() || !stats[tag]) {
    *error = dir + "/statistics.json: no statistics for embodiment '" + (tag.empty() ? embodiment : tag) + "'";
    return false;
  }
  // The source's identity: SHA-256 over its safetensors files in order.
  std::string sha;
  {
    auto ck = Checkpoint::open(dir, error);
    if (!ck) return false;
    Sha256 h;
    std::vector<char> buf(1 << 20);
    for (const auto& shard : ck->shards()) {
      std::FILE* f = std::fopen(shard->path().c_str(), "rb");
      if (f == nullptr) {
        *error = shard->path() + ": cannot read";
        return false;
      }
      std::size_t n;
      while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) h.update(buf.data(), n);
      std::fclose(f);
    }
    sha = h.hex_digest();
  }
  Recorder rec;
  LoadContext ctx;
  ctx.recorder = &rec;
  ctx.spatial_mlp_path = spatial_mlp_path;
  auto head = load_impl(dir, id, kernels::Isa::kScalar, 1, 1, error, precision, &ctx);
  if (!head) return false;
  const Gr00tHeadDims& d = head->dims();
  std::string meta = "{\"format\":\"pointact-device-model\",\"format_version\":1,\"architecture\":\"gr00t_n1.6\",";
  meta += "\"dims\":{\"hidden\":" + std::to_string(d.hidden) + ",\"heads\":" + std::to_string(d.heads) +
          ",\"head_dim\":" + std::to_string(d.head_dim) + ",\"ffn\":" + std::to_string(d.ffn) +
          ",\"vl_width\":" + std::to_string(d.vl_width) + ",\"layers\":" + std::to_string(d.layers) +
          ",\"out_dim\":" + std::to_string(d.out_dim) + ",\"state_dim\":" + std::to_string(d.state_dim) +
          ",\"action_dim\":" + std::to_string(d.action_dim) + ",\"state_hidden\":" + std::to_string(d.state_hidden) +
          ",\"decoder_hidden\":" + std::to_string(d.decoder_hidden) + ",\"timestep_in\":" +
          std::to_string(d.timestep_in) + ",\"horizon\":" + std::to_string(d.horizon) +
          ",\"num_steps\":" + std::to_string(d.num_steps) + ",\"num_buckets\":" + std::to_string(d.num_buckets) + "},";
  meta += "\"embodiment\":{\"tag\":" + json_quote(tag) + ",\"id\":" + std::to_string(id) + "},";
  meta += "\"spatial_mlp\":{\"present\":" + std::string(d.spatial_hidden > 0 ? "true" : "false") +
          ",\"hidden\":" + std::to_string(d.spatial_hidden) +
          ",\"input\":\"displacement d = p_target - p_gripper, metres, base frame\","
          "\"injection\":[\"all_blocks\",\"final_layer\"]},";
  meta += "\"quantization\":{\"scheme\":" +
          std::string(precision == Precision::kInt8
                          ? "\"int8 per-output-channel symmetric; W8A8 token linears, weight-only AdaLN\""
                          : "\"none (fp32)\"") +
          "},";
  meta += "\"normalization\":" + to_json(stats[tag]) + ",";
  meta += "\"source\":{\"path\":" + json_quote(dir) + ",\"sha256\":\"" + sha + "\"}}";
  std::vector<TensorToWrite> out;
  out.reserve(rec.tensors.size());
  for (const auto& t : rec.tensors) out.push_back({t.name, t.dtype, t.shape, t.bytes.data()});
  if (std::string e = write_safetensors(out_path, out, {{"pointact", meta}}); !e.empty()) {
    *error = e;
    return false;
  }
  if (report != nullptr) {
    char line[256];
    for (const auto& [name, err] : rec.quant_error) {
      std::snprintf(line, sizeof line, "%-70s int8 error %.3f %%\n", name.c_str(), 100 * err);
      *report += line;
    }
    std::snprintf(line, sizeof line, "%zu tensors, embodiment '%s' (id %d), source sha256 %s\n", out.size(),
                  tag.c_str(), id, sha.c_str());
    *report += line;
  }
  return true;
}

}  // namespace pointact::models
