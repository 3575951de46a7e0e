// Loading the π0.5 expert: its configuration from a device model or from a checkpoint folder's
// config.json and tensor shapes (both openpi's PyTorch conversion and LeRobot's pi05, whose names carry
// a "model." prefix), then the weights, the arena and the per-step time conditioning.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pi05_head_impl.h"
#include "pointact/core/json_read.h"
#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"
#include "weight_loader.h"

namespace pointact::models {

using kernels::Activation;

namespace {

constexpr const char* kExpert = "paligemma_with_expert.gemma_expert.model.";

// Attention shapes of openpi's Gemma variants (gemma.py get_config): the tensors give widths, not heads.
struct Variant {
  const char* name;
  int heads, kv_heads, head_dim;
};
constexpr Variant kVariants[] = {{"gemma_300m", 8, 1, 256}, {"gemma_300m_lora", 8, 1, 256}, {"dummy", 8, 1, 16}};

struct Source {
  const Checkpoint* tensors = nullptr;
  std::string where, cfg_path;
  std::string root;  // checkpoint tensor names: root + canonical name ("" openpi, "model." LeRobot)
  bool device = false;
  Pi05Dims dims;
  std::string injection = "adarms_cond";
};

// "" or "model." when the expert's first layer is there under that prefix; "?" otherwise.
std::string find_root(const Checkpoint& ck) {
  for (const char* r : {"", "model."}) {
    if (ck.find(std::string(r) + kExpert + "layers.0.self_attn.q_proj.weight") != nullptr) return r;
  }
  return "?";
}

int shape_of(const Checkpoint& ck, const std::string& name, std::size_t dim) {
  const TensorView* t = ck.find(name);
  return (t != nullptr && t->shape.size() > dim) ? static_cast<int>(t->shape[dim]) : -1;
}

Status source_from_checkpoint(const Checkpoint& ck, const std::string& dir, Source* s) {
  s->tensors = &ck;
  s->where = dir;
  s->cfg_path = dir + "/config.json";
  s->root = find_root(ck);
  if (s->root == "?") {
    return Status::error(StatusCode::kFormat, "%s: no π0.5 action expert (tensor '%slayers.0.self_attn.q_proj.weight')",
                         dir.c_str(), kExpert);
  }
  core::Json cfg;
  POINTACT_RETURN_IF_ERROR(core::read_json_file(s->cfg_path, &cfg));
  Pi05Dims& d = s->dims;
  std::string variant;
  try {
    const std::string c = "config";
    // LeRobot's pi05 names first, then openpi's converted config.json.
    d.horizon =
        cfg.contains("chunk_size") ? core::json_int(cfg, c, "chunk_size") : core::json_int(cfg, c, "action_horizon");
    d.action_dim = cfg.contains("max_action_dim") ? core::json_int(cfg, c, "max_action_dim")
                                                  : core::json_int(cfg, c, "action_dim");
    d.num_steps = cfg.contains("num_inference_steps") ? core::json_int(cfg, c, "num_inference_steps") : 10;
    variant = core::json_string(cfg, c, "action_expert_variant");
    for (const char* key : {"min_period", "max_period"}) {
      if (!cfg.contains(key)) continue;
      if (!cfg[key].is_number()) throw core::JsonFieldError(c + "." + key + " is not a number");
      (std::string(key) == "min_period" ? d.min_period : d.max_period) = cfg[key].get<double>();
    }
  } catch (const core::JsonFieldError& e) {
    return Status::error(StatusCode::kFormat, "%s: missing or malformed field (%s)", s->cfg_path.c_str(), e.what());
  }
  const Variant* v = nullptr;
  std::string known;
  for (const Variant& k : kVariants) {
    if (variant == k.name) v = &k;
    known += (known.empty() ? "" : ", ") + std::string(k.name);
  }
  if (v == nullptr) {
    return Status::error(StatusCode::kFormat, "%s: action_expert_variant '%s' is not one pointact knows (%s)",
                         s->cfg_path.c_str(), variant.c_str(), known.c_str());
  }
  d.heads = v->heads;
  d.kv_heads = v->kv_heads;
  d.head_dim = v->head_dim;
  const std::string E = s->root + kExpert;
  d.width = shape_of(ck, s->root + "action_in_proj.weight", 0);
  d.ffn = shape_of(ck, E + "layers.0.mlp.gate_proj.weight", 0);
  d.depth = 0;
  while (ck.find(E + "layers." + std::to_string(d.depth) + ".self_attn.q_proj.weight") != nullptr) ++d.depth;
  const TensorView* fc1 = ck.find(s->root + "spatial_mlp.fc1.weight");
  d.spatial_hidden = fc1 != nullptr && fc1->shape.size() == 2 ? static_cast<int>(fc1->shape[0]) : 0;
  return Status::ok();
}

Status source_from_device_model(const DeviceModel& model, Source* s) {
  if (model.info.architecture != kArchitecturePi05) {
    return Status::error(StatusCode::kFormat, "%s: holds a %s model, not a π0.5 action expert", model.path.c_str(),
                         model.info.architecture.c_str());
  }
  s->tensors = model.tensors.get();
  s->where = model.path;
  s->cfg_path = model.path + " (metadata 'pointact')";
  s->device = true;
  s->dims = model.info.pi05;
  if (model.info.injection.size() != 1) {
    return Status::error(StatusCode::kFormat, "%s: spatial_mlp.injection must hold one entry for π0.5, has %zu",
                         s->cfg_path.c_str(), model.info.injection.size());
  }
  s->injection = model.info.injection[0];
  return Status::ok();
}

// Per-step constants: the flow times (openpi steps t from 1 by dt = −1/steps, in float32), the time
// sinusoid, and for the default injection the whole time MLP (it then depends on the step alone).
bool compute_time_constants(Pi05Head::Impl& m) {
  const Pi05HeadDims& d = m.d;
  const int w = d.width, half = w / 2;
  const float dt = -1.0f / static_cast<float>(d.num_steps);
  float t = 1.0f;
  m.times.clear();
  for (int s = 0; s < d.num_steps; ++s, t += dt) m.times.push_back(t);
  for (int s = 0; s < d.num_steps; ++s) {
    float* row = m.sinus.data() + static_cast<std::size_t>(s) * w;
    // posemb_sincos: period_i = min · (max / min)^(i / (half − 1)), input t · 2π / period; [sin, cos].
    for (int i = 0; i < half; ++i) {
      const double fraction = half > 1 ? static_cast<double>(i) / (half - 1) : 0.0;
      const double period = d.min_period * std::pow(d.max_period / d.min_period, fraction);
      const double arg = static_cast<double>(m.times[s]) * (2.0 * M_PI / period);
      row[i] = static_cast<float>(std::sin(arg));
      row[half + i] = static_cast<float>(std::cos(arg));
    }
  }
  bool ok = apply(m.time_in, m.sinus.data(), d.num_steps, w, m.th.data(), w, Activation::kSilu, m.qws, nullptr);
  ok &= apply(m.time_out, m.th.data(), d.num_steps, w, m.time_cond.data(), w, Activation::kSilu, m.qws, nullptr);
  return ok;
}

Status load_impl(const Source& s, kernels::Isa isa, int max_prefix_tokens, int threads, Precision precision,
                 TensorRecorder* recorder, const std::string& spatial_mlp_path, std::unique_ptr<Pi05Head::Impl>* out) {
  Pi05Dims dims = s.dims;
  std::unique_ptr<Checkpoint> spatial_ck;
  if (!spatial_mlp_path.empty()) {
    std::string err;
    spatial_ck = Checkpoint::open(spatial_mlp_path, &err);
    if (!spatial_ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
    const TensorView* fc1 = spatial_ck->find("spatial_mlp.fc1.weight");
    if (fc1 == nullptr || fc1->shape.size() != 2) {
      return Status::error(StatusCode::kFormat, "%s: no tensor 'spatial_mlp.fc1.weight' [h, 3]",
                           spatial_mlp_path.c_str());
    }
    dims.spatial_hidden = static_cast<int>(fc1->shape[0]);
  }
  POINTACT_RETURN_IF_ERROR(check_pi05_dims(dims, s.cfg_path));
  if (s.injection != "adarms_cond" && s.injection != "time_mlp_input") {
    return Status::error(StatusCode::kFormat,
                         "%s: spatial_mlp.injection '%s' is neither adarms_cond nor time_mlp_input", s.cfg_path.c_str(),
                         s.injection.c_str());
  }
  if (max_prefix_tokens < 1 || max_prefix_tokens + dims.horizon > kernels::kMaxAttentionKeys) {
    return Status::error(StatusCode::kInvalidArgument,
                         "prefix capacity %d outside [1, %d] (the attention takes %d keys, %d of them the actions)",
                         max_prefix_tokens, kernels::kMaxAttentionKeys - dims.horizon, kernels::kMaxAttentionKeys,
                         dims.horizon);
  }
  auto impl = std::make_unique<Pi05Head::Impl>();
  Pi05Head::Impl& m = *impl;
  static_cast<Pi05Dims&>(m.d) = dims;
  m.d.max_prefix_tokens = max_prefix_tokens;
  m.isa = isa;
  m.threads = threads < 1 ? 1 : threads;
  m.injection = s.injection;
  const Pi05HeadDims& d = m.d;
  const int w = d.width, qw = d.heads * d.head_dim;
  m.kv_width = d.kv_heads * d.head_dim;
  m.max_keys = max_prefix_tokens + d.horizon;
  const Checkpoint& ck = *s.tensors;
  // A checkpoint's names carry its root; the device model stores the canonical names.
  Loader L{ck, {}, s.device, recorder, {}, m.weights};
  auto name = [&](const std::string& canonical) { return (s.device ? std::string() : s.root) + canonical; };
  // Converting, the recorder must see canonical names: load under the checkpoint's, record under ours.
  struct Renamer final : TensorRecorder {
    TensorRecorder* next = nullptr;
    std::size_t strip = 0;
    void tensor(const std::string& n, DType t, const std::vector<std::int64_t>& shape, const void* data,
                std::size_t bytes) override {
      next->tensor(n.substr(strip), t, shape, data, bytes);
    }
    void quantised(const std::string& prefix, double e) override { next->quantised(prefix.substr(strip), e); }
    void block_loaded(int index, int count) override { next->block_loaded(index, count); }
  } renamer;
  if (recorder != nullptr && !s.device) {
    renamer.next = recorder;
    renamer.strip = s.root.size();
    L.recorder = &renamer;
  }
  const bool q8 = precision == Precision::kInt8;
  // int8: the token linears (M = horizon) are W8A8; the adaRMS regressions (M = steps) int8 weight-only;
  // the action projections, time MLP and spatial MLP stay fp32 (small, and at the flow's ends).
  const Kind w8a8 = q8 ? Kind::kW8A8 : Kind::kF32;
  const Kind wonly = q8 ? Kind::kInt8WeightOnly : Kind::kF32;
  m.act_in = L.linear(isa, name("action_in_proj"), w, d.action_dim);
  m.act_out = L.linear(isa, name("action_out_proj"), d.action_dim, w);
  m.time_in = L.linear(isa, name("time_mlp_in"), w, w);
  m.time_out = L.linear(isa, name("time_mlp_out"), w, w);
  const std::string E = name(kExpert);
  for (int i = 0; i < d.depth; ++i) {
    const std::string l = E + "layers." + std::to_string(i) + ".";
    Pi05Head::Impl::Layer layer;
    layer.mod_attn = L.linear(isa, l + "input_layernorm.dense", 3 * w, w, wonly);
    layer.mod_ffn = L.linear(isa, l + "post_attention_layernorm.dense", 3 * w, w, wonly);
    layer.q = L.linear(isa, l + "self_attn.q_proj", qw, w, w8a8, false);
    layer.k = L.linear(isa, l + "self_attn.k_proj", m.kv_width, w, w8a8, false);
    layer.v = L.linear(isa, l + "self_attn.v_proj", m.kv_width, w, w8a8, false);
    layer.o = L.linear(isa, l + "self_attn.o_proj", w, qw, w8a8, false);
    layer.gate = L.linear(isa, l + "mlp.gate_proj", d.ffn, w, w8a8, false);
    layer.up = L.linear(isa, l + "mlp.up_proj", d.ffn, w, w8a8, false);
    layer.down = L.linear(isa, l + "mlp.down_proj", w, d.ffn, w8a8, false);
    m.layers.push_back(layer);
    if (recorder != nullptr) recorder->block_loaded(i, d.depth);
  }
  m.final_mod = L.linear(isa, E + "norm.dense", 3 * w, w, wonly);
  if (d.spatial_hidden > 0) {
    Loader Ls{spatial_ck ? *spatial_ck : ck, {}, s.device && !spatial_ck, L.recorder, {}, m.weights};
    const std::string sp = spatial_ck ? std::string("spatial_mlp.") : name("spatial_mlp.");
    if (spatial_ck && recorder != nullptr && !s.device) Ls.recorder = recorder;  // its names are canonical already
    m.sp1 = Ls.linear(isa, sp + "fc1", d.spatial_hidden, 3);
    m.sp2 = Ls.linear(isa, sp + "fc2", w, d.spatial_hidden);
    if (L.error.empty() && !Ls.error.empty()) L.error = (spatial_ck ? spatial_mlp_path + ": " : "") + Ls.error;
    if (!spatial_ck) L.used.insert(Ls.used.begin(), Ls.used.end());
  }
  if (L.error.empty() && s.device) {
    for (const TensorView* t : ck.tensors()) {
      if (L.used.count(t->name) == 0) {
        L.error = "tensor '" + t->name + "' is not part of the model its metadata describes";
        break;
      }
    }
  }
  if (!L.error.empty()) return Status::error(StatusCode::kFormat, "%s: %s", s.where.c_str(), L.error.c_str());

  const std::size_t H = static_cast<std::size_t>(d.horizon), S = static_cast<std::size_t>(d.num_steps);
  m.kt_blocks = kernels::attention_kt_blocks(m.max_keys);
  ArenaPlan plan;
  plan.add(&m.kcache, static_cast<std::size_t>(d.depth) * d.kv_heads * m.kt_blocks * 32 * d.head_dim);
  plan.add(&m.vcache, static_cast<std::size_t>(d.depth) * m.max_keys * m.kv_width);
  plan.add(&m.kact, H * m.kv_width);
  plan.add(&m.sinus, S * w);
  plan.add(&m.time_cond, S * w);
  plan.add(&m.cond, S * w);
  plan.add(&m.mod, (2 * static_cast<std::size_t>(d.depth) + 1) * S * 3 * w);
  plan.add(&m.th, S * w);
  plan.add(&m.x, H * d.action_dim);
  plan.add(&m.z, H * w);
  plan.add(&m.hn, H * w);
  plan.add(&m.q, H * qw);
  plan.add(&m.attn, H * qw);
  plan.add(&m.tmp, std::max(H, S) * w);  // the token linears' outputs, and the time MLP's hidden (S rows)
  plan.add(&m.g, H * d.ffn);
  plan.add(&m.u, H * d.ffn);
  plan.add(&m.vel, H * d.action_dim);
  plan.add(&m.rope_cos, H * (d.head_dim / 2));
  plan.add(&m.rope_sin, H * (d.head_dim / 2));
  plan.add(&m.spatial_h, d.spatial_hidden > 0 ? d.spatial_hidden : 1);
  plan.add(&m.zspatial, w);
  {
    kernels::AttentionShape widest{d.horizon,  m.max_keys, d.heads, d.head_dim, qw,
                                   m.kv_width, m.kv_width, qw,      d.kv_heads};
    plan.add(&m.scratch, kernels::attention_scratch_floats(widest) * m.threads);
  }
  const int max_rows = std::max(d.horizon, d.num_steps), max_k = std::max({d.ffn, qw, w});
  plan.add_bytes(&m.qws, kernels::qlinear_workspace_bytes(max_rows, max_k, m.threads));
  plan.add_bytes(reinterpret_cast<void**>(&m.key_mask), static_cast<std::size_t>(m.max_keys));
  store_trim(&m.weights);  // every linear is packed: give back the last slab's unused end
  m.arena_bytes = plan.bytes;
  m.arena = aligned_bytes(plan.bytes);
  if (!m.arena)
    return Status::error(StatusCode::kUnavailable, "cannot allocate the %zu-byte activation arena", plan.bytes);
  plan.commit(m.arena.get());
  if (!compute_time_constants(m)) {
    return Status::error(StatusCode::kInternal,
                         "%s: the time MLP could not run (weights packed for an ISA this build lacks?)",
                         s.where.c_str());
  }
  auto params = [](const Linear& l) { return static_cast<std::int64_t>(l.out) * l.in + l.out; };
  std::vector<Linear*> all = {&m.act_in, &m.act_out, &m.time_in, &m.time_out, &m.final_mod, &m.sp1, &m.sp2};
  for (auto& layer : m.layers) {
    for (Linear* l :
         {&layer.mod_attn, &layer.mod_ffn, &layer.q, &layer.k, &layer.v, &layer.o, &layer.gate, &layer.up, &layer.down})
      all.push_back(l);
  }
  for (Linear* l : all) {
    if (l->out <= 0) continue;
    l->packed_bytes = packed_bytes(isa, *l);
    m.weight_bytes += l->packed_bytes;
    if (l != &m.sp1 && l != &m.sp2) m.params += params(*l);
  }
  // Gemma's projections have no bias: do not count the zeros packed in their place.
  for (auto& layer : m.layers) {
    for (Linear* l : {&layer.q, &layer.k, &layer.v, &layer.o, &layer.gate, &layer.up, &layer.down}) m.params -= l->out;
  }
  *out = std::move(impl);
  return Status::ok();
}

}  // namespace

Pi05Head::~Pi05Head() = default;

Status Pi05Head::load(const DeviceModel& model, kernels::Isa isa, int max_prefix_tokens, int threads,
                      Precision precision, std::unique_ptr<Pi05Head>* out) {
  Source s;
  POINTACT_RETURN_IF_ERROR(source_from_device_model(model, &s));
  std::unique_ptr<Impl> impl;
  POINTACT_RETURN_IF_ERROR(load_impl(s, isa, max_prefix_tokens, threads, precision, nullptr, "", &impl));
  std::unique_ptr<Pi05Head> head(new Pi05Head());
  head->dims_ = impl->d;
  head->impl_ = std::move(impl);
  *out = std::move(head);
  return Status::ok();
}

Status Pi05Head::load(const std::string& path, kernels::Isa isa, int max_prefix_tokens, int threads,
                      Precision precision, std::unique_ptr<Pi05Head>* out, const std::string& spatial_mlp_path) {
  std::string err;
  auto ck = Checkpoint::open(path, &err);
  if (!ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  if (is_device_model(*ck)) {
    if (!spatial_mlp_path.empty()) {
      return Status::error(StatusCode::kInvalidArgument,
                           "%s: a device model carries its spatial MLP (--spatial-mlp is for checkpoints)",
                           path.c_str());
    }
    DeviceModel model;
    model.path = path;
    POINTACT_RETURN_IF_ERROR(parse_device_model_metadata(ck->shards()[0]->metadata().at("pointact"),
                                                         path + " (metadata 'pointact')", &model.info));
    model.tensors = std::move(ck);
    return load(model, isa, max_prefix_tokens, threads, precision, out);
  }
  Source s;
  POINTACT_RETURN_IF_ERROR(source_from_checkpoint(*ck, path, &s));
  std::unique_ptr<Impl> impl;
  POINTACT_RETURN_IF_ERROR(load_impl(s, isa, max_prefix_tokens, threads, precision, nullptr, spatial_mlp_path, &impl));
  std::unique_ptr<Pi05Head> head(new Pi05Head());
  head->dims_ = impl->d;
  head->impl_ = std::move(impl);
  *out = std::move(head);
  return Status::ok();
}

Status Pi05Head::load_for_conversion(const std::string& checkpoint_dir, Precision precision,
                                     const std::string& spatial_mlp_path, TensorRecorder* recorder,
                                     std::unique_ptr<Pi05Head>* out) {
  std::string err;
  auto ck = Checkpoint::open(checkpoint_dir, &err);
  if (!ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  Source s;
  POINTACT_RETURN_IF_ERROR(source_from_checkpoint(*ck, checkpoint_dir, &s));
  std::unique_ptr<Impl> impl;
  POINTACT_RETURN_IF_ERROR(load_impl(s, kernels::Isa::kScalar, 1, 1, precision, recorder, spatial_mlp_path, &impl));
  std::unique_ptr<Pi05Head> head(new Pi05Head());
  head->dims_ = impl->d;
  head->impl_ = std::move(impl);
  *out = std::move(head);
  return Status::ok();
}

bool Pi05Head::is_pi05(const std::string& path) {
  std::string err;
  auto ck = Checkpoint::open(path, &err);
  if (!ck) return false;
  if (!is_device_model(*ck)) return find_root(*ck) != "?";
  DeviceModelInfo info;
  return parse_device_model_metadata(ck->shards()[0]->metadata().at("pointact"), path, &info).is_ok() &&
         info.architecture == kArchitecturePi05;
}

const std::string& Pi05Head::injection() const { return impl_->injection; }
std::int64_t Pi05Head::parameters() const { return impl_->params; }
std::size_t Pi05Head::weight_bytes() const { return impl_->weight_bytes; }
std::size_t Pi05Head::activation_bytes() const { return impl_->arena_bytes; }

}  // namespace pointact::models
