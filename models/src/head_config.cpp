#include "head_config.h"

#include "pointact/core/json_read.h"
#include "pointact/kernels/attention.h"

namespace pointact::models {

namespace {
constexpr const char* kPrefix = "action_head.";
}

Status source_from_device_model(const DeviceModel& model, int embodiment, HeadSource* out) {
  if (model.info.architecture != kArchitectureGr00t) {
    return Status::error(StatusCode::kFormat, "%s: holds a %s model, not a GR00T N1.6 head", model.path.c_str(),
                         model.info.architecture.c_str());
  }
  out->tensors = model.tensors.get();
  out->where = model.path;
  out->cfg_path = model.path + " (metadata 'pointact')";
  out->device = true;
  out->dims = model.info.dims;
  out->num_embodiments = 1;
  out->injection = model.info.injection;
  const int stored = model.info.embodiment_id;
  if (embodiment >= 0 && embodiment != stored) {
    return Status::error(StatusCode::kInvalidArgument, "%s: converted for embodiment %d, asked for %d",
                         out->cfg_path.c_str(), stored, embodiment);
  }
  out->embodiment = stored;
  return Status::ok();
}

Status source_from_checkpoint(const Checkpoint& ck, const std::string& dir, int embodiment, HeadSource* out) {
  const std::string P = kPrefix;
  out->tensors = &ck;
  out->where = dir;
  out->cfg_path = dir + "/config.json";
  out->device = false;
  out->embodiment = embodiment;
  auto shape_of = [&](const std::string& name, std::size_t dim) -> int {
    const TensorView* t = ck.find(name);
    return (t != nullptr && t->shape.size() > dim) ? static_cast<int>(t->shape[dim]) : -1;
  };
  HeadDims& d = out->dims;
  core::Json cfg;
  POINTACT_RETURN_IF_ERROR(core::read_json_file(out->cfg_path, &cfg));
  try {
    const std::string c = "config";
    d.horizon = core::json_int(cfg, c, "action_horizon");
    d.state_dim = core::json_int(cfg, c, "max_state_dim");
    d.action_dim = core::json_int(cfg, c, "max_action_dim");
    d.num_steps = core::json_int(cfg, c, "num_inference_timesteps");
    d.num_buckets = core::json_int(cfg, c, "num_timestep_buckets");
    const core::Json& dit = core::json_field(cfg, c, "diffusion_model_cfg");
    d.heads = core::json_int(dit, c + ".diffusion_model_cfg", "num_attention_heads");
    d.head_dim = core::json_int(dit, c + ".diffusion_model_cfg", "attention_head_dim");
  } catch (const core::JsonFieldError& e) {
    return Status::error(StatusCode::kFormat, "%s: missing or malformed field (%s)", out->cfg_path.c_str(), e.what());
  }
  d.hidden = shape_of(P + "position_embedding.weight", 1);
  d.vl_width = shape_of(P + "vlln.weight", 0);
  d.ffn = shape_of(P + "model.transformer_blocks.0.ff.net.0.proj.weight", 0);
  d.out_dim = shape_of(P + "model.proj_out_2.weight", 0);
  d.state_hidden = shape_of(P + "state_encoder.layer1.W", 2);
  d.decoder_hidden = shape_of(P + "action_decoder.layer1.W", 2);
  d.timestep_in = shape_of(P + "model.timestep_encoder.timestep_embedder.linear_1.weight", 1);
  d.spatial_hidden = ck.find(P + "spatial_mlp.fc1.weight") != nullptr ? shape_of(P + "spatial_mlp.fc1.weight", 0) : 0;
  out->num_embodiments = shape_of(P + "state_encoder.layer1.W", 0);
  d.layers = 0;
  while (ck.find(P + "model.transformer_blocks." + std::to_string(d.layers) + ".norm1.linear.weight") != nullptr) {
    ++d.layers;
  }
  return Status::ok();
}

Status check_head_source(const HeadSource& s, int max_vl_tokens) {
  const HeadDims& d = s.dims;
  if (d.hidden <= 0 || d.vl_width <= 0 || d.ffn <= 0 || d.out_dim <= 0 || d.state_hidden <= 0 ||
      d.decoder_hidden <= 0 || d.timestep_in <= 0 || s.num_embodiments <= 0 || d.layers == 0) {
    return Status::error(StatusCode::kFormat,
                         "%s: not a GR00T N1.6 head (position_embedding, vlln, transformer_blocks.0, proj_out_2, "
                         "state_encoder, action_decoder or timestep_encoder tensors missing)",
                         s.where.c_str());
  }
  // Every dimension in a sane range before anything is sized from it: a bad config or metadata must be
  // refused, never turned into a huge or negative allocation.
  POINTACT_RETURN_IF_ERROR(check_head_dims(d, s.cfg_path));
  if (!s.device && (s.embodiment < 0 || s.embodiment >= s.num_embodiments)) {
    return Status::error(StatusCode::kInvalidArgument,
                         "embodiment id %d outside the checkpoint's %d (a GR00T checkpoint holds all embodiments: "
                         "choose one)",
                         s.embodiment, s.num_embodiments);
  }
  if (d.horizon + 1 > kernels::kMaxAttentionQueries || max_vl_tokens > kernels::kMaxAttentionKeys ||
      max_vl_tokens < 1) {
    return Status::error(StatusCode::kInvalidArgument, "horizon + 1 must be ≤ %d and VL tokens in [1, %d]",
                         kernels::kMaxAttentionQueries, kernels::kMaxAttentionKeys);
  }
  return Status::ok();
}

}  // namespace pointact::models
