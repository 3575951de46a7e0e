#include <algorithm>
#include <cstdio>
#include <set>

#include "gr00t_head_impl.h"
#include "head_config.h"
#include "pointact/kernels/attention.h"
#include "weight_loader.h"

namespace pointact::models {

using kernels::Activation;

Status Gr00tHead::load_impl(const HeadSource& source, kernels::Isa isa, int max_vl_tokens, int threads,
                            Precision precision, LoadContext* ctx, std::unique_ptr<Gr00tHead>* out) {
  const std::string P = "action_head.";
  HeadSource s = source;
  HeadDims& dims = s.dims;
  std::unique_ptr<Checkpoint> spatial_ck;
  if (!ctx->spatial_mlp_path.empty()) {
    std::string err;
    spatial_ck = Checkpoint::open(ctx->spatial_mlp_path, &err);
    if (!spatial_ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
    const TensorView* fc1 = spatial_ck->find(P + "spatial_mlp.fc1.weight");
    if (fc1 == nullptr || fc1->shape.size() != 2) {
      return Status::error(StatusCode::kFormat, "%s: no tensor 'action_head.spatial_mlp.fc1.weight' [h, 3]",
                           ctx->spatial_mlp_path.c_str());
    }
    dims.spatial_hidden = static_cast<int>(fc1->shape[0]);
  }
  const Checkpoint* ck = s.tensors;
  const std::string& cfg_path = s.cfg_path;
  const std::vector<std::string>& injection = s.injection;
  POINTACT_RETURN_IF_ERROR(check_head_source(s, max_vl_tokens));
  const bool device = s.device;
  const int E = s.num_embodiments;
  const int eid = device ? 0 : s.embodiment;
  Gr00tHeadDims d;
  static_cast<HeadDims&>(d) = dims;
  d.max_vl_tokens = max_vl_tokens;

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
      return Status::error(StatusCode::kFormat,
                           "%s: spatial_mlp.injection entry '%s' is not all_blocks, final_layer or block:<0..%d>",
                           cfg_path.c_str(), e.c_str(), d.layers - 1);
    }
  }
  Loader L{*ck, {}, device, ctx->recorder, {}, m.weights};
  const int hd = d.hidden;
  m.vlln_w = L.vec(P + "vlln.weight", d.vl_width);
  m.vlln_b = L.vec(P + "vlln.bias", d.vl_width);
  const TensorView* pos_t = ck->find(P + "position_embedding.weight");
  const int pos_rows = device ? d.horizon : (pos_t != nullptr ? static_cast<int>(pos_t->shape[0]) : -1);
  const TensorView* pos = L.get(P + "position_embedding.weight", {pos_rows, hd});
  if (pos != nullptr && pos->shape[0] < d.horizon) L.error = "position_embedding has fewer rows than the horizon";
  m.pos_emb = L.floats(pos, 0, static_cast<std::size_t>(d.horizon) * hd);  // empty once an error is set
  record(ctx->recorder, P + "position_embedding.weight", DType::kF32, {d.horizon, hd}, m.pos_emb);
  m.state1 = L.category(isa, P + "state_encoder.layer1", E, eid, d.state_dim, d.state_hidden);
  m.state2 = L.category(isa, P + "state_encoder.layer2", E, eid, d.state_hidden, hd);
  m.act1 = L.category(isa, P + "action_encoder.W1", E, eid, d.action_dim, hd);
  // int8: the DiT's and action encoder's token linears are W8A8; the AdaLN regressions (M = steps) are
  // int8 weight-only (fp32 activations); timestep encoder, final projection, small MLPs stay fp32 (DESIGN §6).
  const bool q8 = precision == Precision::kInt8;
  const Kind w8a8 = q8 ? Kind::kW8A8 : Kind::kF32;
  const Kind wonly = q8 ? Kind::kInt8WeightOnly : Kind::kF32;
  m.act2 = L.category(isa, P + "action_encoder.W2", E, eid, 2 * hd, hd, w8a8);
  m.act3 = L.category(isa, P + "action_encoder.W3", E, eid, hd, hd, w8a8);
  const std::string te = P + "model.timestep_encoder.timestep_embedder.";
  m.t1 = L.linear(isa, te + "linear_1", hd, d.timestep_in);
  m.t2 = L.linear(isa, te + "linear_2", hd, hd);
  for (int i = 0; i < d.layers; ++i) {
    const std::string b = P + "model.transformer_blocks." + std::to_string(i) + ".";
    Impl::Block blk;
    blk.cross = i % 2 == 0;
    blk.mask = blk.cross ? (i % 4 == 0 ? KeyMask::kText : KeyMask::kImage) : KeyMask::kAll;
    blk.spatial = all_blocks || injected_blocks.count(i) != 0;
    const int kv_in = blk.cross ? d.vl_width : hd;
    blk.ada = L.linear(isa, b + "norm1.linear", 2 * hd, hd, wonly);
    blk.q = L.linear(isa, b + "attn1.to_q", hd, hd, w8a8);
    blk.k = L.linear(isa, b + "attn1.to_k", hd, kv_in, w8a8);
    blk.v = L.linear(isa, b + "attn1.to_v", hd, kv_in, w8a8);
    blk.o = L.linear(isa, b + "attn1.to_out.0", hd, hd, w8a8);
    blk.ff0 = L.linear(isa, b + "ff.net.0.proj", d.ffn, hd, w8a8);
    blk.ff2 = L.linear(isa, b + "ff.net.2", hd, d.ffn, w8a8);
    m.blocks.push_back(blk);
    if (ctx->recorder != nullptr) ctx->recorder->block_loaded(i, d.layers);
  }
  m.proj_out_1 = L.linear(isa, P + "model.proj_out_1", 2 * hd, hd, wonly);
  m.proj_out_2 = L.linear(isa, P + "model.proj_out_2", d.out_dim, hd);
  m.dec1 = L.category(isa, P + "action_decoder.layer1", E, eid, d.out_dim, d.decoder_hidden);
  m.dec2 = L.category(isa, P + "action_decoder.layer2", E, eid, d.decoder_hidden, d.action_dim);
  if (d.spatial_hidden > 0) {
    Loader Ls{spatial_ck ? *spatial_ck : *ck, {}, device && !spatial_ck, ctx->recorder, {}, m.weights};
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
  if (!L.error.empty()) return Status::error(StatusCode::kFormat, "%s: %s", s.where.c_str(), L.error.c_str());
  const int T = 1 + d.horizon, H = d.horizon, V = max_vl_tokens;
  ArenaPlan plan;
  auto buf = [&plan](FloatSpan& v, std::size_t n) { plan.add(&v, n); };
  buf(m.vl, static_cast<std::size_t>(V) * d.vl_width);
  buf(m.state_feat, hd);
  const std::size_t S = static_cast<std::size_t>(d.num_steps);
  buf(m.silu_cond, S * hd);
  buf(m.silu_temb, S * hd);
  buf(m.mod, (m.blocks.size() + 1) * S * 2 * hd);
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
  const int pool_threads = threads < 1 ? 1 : threads;
  std::size_t qws_bytes = kernels::qlinear_workspace_bytes(max_rows, max_k, pool_threads);
  for (const auto& blk : m.blocks)
    qws_bytes = std::max(qws_bytes, ffn_workspace_bytes(blk.ff0, blk.ff2, T, pool_threads));
  plan.add_bytes(&m.qws, qws_bytes);
  const bool w8a8_cross = std::any_of(m.blocks.begin(), m.blocks.end(),
                                      [](const Impl::Block& b) { return b.cross && b.k.kind == Kind::kW8A8; });
  if (w8a8_cross) plan.add_bytes(&m.vlq, kernels::qactivations_bytes(V, d.vl_width));
  plan.add_bytes(reinterpret_cast<void**>(&m.cached_image_mask), static_cast<std::size_t>(V));
  plan.add_bytes(reinterpret_cast<void**>(&m.cached_attention_mask), static_cast<std::size_t>(V));
  store_trim(&m.weights);  // every linear is packed: give back the last slab's unused end
  m.arena_bytes = plan.bytes;
  m.arena = aligned_bytes(plan.bytes);
  if (!m.arena) {
    return Status::error(StatusCode::kUnavailable, "cannot allocate the %zu-byte activation arena", plan.bytes);
  }
  plan.commit(m.arena.get());
  if (!compute_step_constants(m)) {
    return Status::error(StatusCode::kInternal,
                         "%s: the timestep encoder could not run (weights packed for an ISA this build lacks?)",
                         s.where.c_str());
  }
  // Parameter count of the DiT as the spec counts it (timestep encoder, blocks, final layer).
  auto lin_params = [](const Linear& l) { return static_cast<std::int64_t>(l.out) * l.in + l.out; };
  m.dit_params = lin_params(m.t1) + lin_params(m.t2) + lin_params(m.proj_out_1) + lin_params(m.proj_out_2);
  for (const auto& blk : m.blocks) {
    for (const Linear* l : {&blk.ada, &blk.q, &blk.k, &blk.v, &blk.o, &blk.ff0, &blk.ff2})
      m.dit_params += lin_params(*l);
  }
  for (Linear* l : {&m.state1, &m.state2, &m.act1, &m.act2, &m.act3, &m.t1, &m.t2, &m.proj_out_1, &m.proj_out_2,
                    &m.dec1, &m.dec2, &m.sp1, &m.sp2}) {
    if (l->out > 0) l->packed_bytes = packed_bytes(isa, *l);
    m.weight_bytes += l->packed_bytes;
  }
  for (auto& blk : m.blocks) {
    for (Linear* l : {&blk.ada, &blk.q, &blk.k, &blk.v, &blk.o, &blk.ff0, &blk.ff2}) {
      l->packed_bytes = packed_bytes(isa, *l);
      m.weight_bytes += l->packed_bytes;
    }
  }
  std::unique_ptr<Gr00tHead> head(new Gr00tHead());
  head->dims_ = d;
  head->impl_ = std::move(impl);
  *out = std::move(head);
  return Status::ok();
}

Status Gr00tHead::load(const DeviceModel& model, kernels::Isa isa, int max_vl_tokens, int threads, Precision precision,
                       std::unique_ptr<Gr00tHead>* out) {
  HeadSource source;
  POINTACT_RETURN_IF_ERROR(source_from_device_model(model, -1, &source));
  LoadContext ctx;
  return load_impl(source, isa, max_vl_tokens, threads, precision, &ctx, out);
}

std::unique_ptr<Gr00tHead> Gr00tHead::load(const std::string& path, int embodiment, kernels::Isa isa, int max_vl_tokens,
                                           int threads, std::string* error, Precision precision) {
  std::unique_ptr<Gr00tHead> head;
  auto fail = [&](const Status& st) {
    *error = st.message();
    return nullptr;
  };
  auto ck = Checkpoint::open(path, error);
  if (!ck) return nullptr;
  HeadSource source;
  LoadContext ctx;
  if (is_device_model(*ck)) {
    DeviceModel model;
    model.path = path;
    Status st = parse_device_model_metadata(ck->shards()[0]->metadata().at("pointact"), path + " (metadata 'pointact')",
                                            &model.info);
    model.tensors = std::move(ck);
    if (st.is_ok()) st = source_from_device_model(model, embodiment, &source);
    if (st.is_ok()) st = load_impl(source, isa, max_vl_tokens, threads, precision, &ctx, &head);
    if (!st.is_ok()) return fail(st);
    return head;
  }
  Status st = source_from_checkpoint(*ck, path, embodiment, &source);
  if (st.is_ok()) st = load_impl(source, isa, max_vl_tokens, threads, precision, &ctx, &head);
  if (!st.is_ok()) return fail(st);
  return head;
}

Status Gr00tHead::load_for_conversion(const std::string& checkpoint_dir, int embodiment, Precision precision,
                                      const std::string& spatial_mlp_path, TensorRecorder* recorder,
                                      std::unique_ptr<Gr00tHead>* out) {
  std::string err;
  auto ck = Checkpoint::open(checkpoint_dir, &err);
  if (!ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  HeadSource source;
  POINTACT_RETURN_IF_ERROR(source_from_checkpoint(*ck, checkpoint_dir, embodiment, &source));
  LoadContext ctx;
  ctx.recorder = recorder;
  ctx.spatial_mlp_path = spatial_mlp_path;
  return load_impl(source, kernels::Isa::kScalar, 1, 1, precision, &ctx, out);
}

}  // namespace pointact::models
