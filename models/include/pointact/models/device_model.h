// The pointact device model (one safetensors file, models/README.md): the one owner of its format. It
// reads the whole "pointact" metadata (architecture — GR00T N1.6's head or π0.5's action expert — dims,
// spatial-MLP injection points, embodiment, normalisation statistics, quantisation, provenance) and writes
// it back; the head is built from a parsed model, and the file is opened once.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pointact/core/status.h"
#include "pointact/models/safetensors.h"

namespace pointact::models {

/// The dimensions of a GR00T N1.6 head, as the device model records them.
struct HeadDims {
  int hidden = 0, heads = 0, head_dim = 0, ffn = 0, vl_width = 0, layers = 0, out_dim = 0;
  int state_dim = 0, action_dim = 0, state_hidden = 0, decoder_hidden = 0, timestep_in = 0;
  int horizon = 0, num_steps = 0, num_buckets = 0;
  int spatial_hidden = 0;  ///< 0: no spatial MLP
};

/// The dimensions of a π0.5 action expert (openpi's Gemma expert, `gemma_300m` at full size), as the
/// device model records them.
struct Pi05Dims {
  int width = 0, depth = 0, ffn = 0, heads = 0, kv_heads = 0, head_dim = 0;
  int action_dim = 0, horizon = 0, num_steps = 0;
  int spatial_hidden = 0;                      ///< 0: no spatial MLP
  double min_period = 4e-3, max_period = 4.0;  ///< the flow time's sinusoid (openpi's posemb_sincos)
};

/// The architectures a device model holds (metadata "architecture").
inline constexpr const char* kArchitectureGr00t = "gr00t_n1.6";
inline constexpr const char* kArchitecturePi05 = "pi0.5";

/// GR00T's min-max statistics of one embodiment, concatenated in the order the statistics list their keys.
struct Normalization {
  std::vector<double> state_min, state_max;    ///< one entry per raw state dimension
  std::vector<double> action_min, action_max;  ///< one entry per raw action dimension
};

struct DeviceModelInfo {
  std::string architecture = kArchitectureGr00t;
  HeadDims dims;  ///< GR00T N1.6
  Pi05Dims pi05;  ///< π0.5
  /// Where z_spatial joins. GR00T: the AdaLN consumers that receive cond = temb + z_spatial ("all_blocks",
  /// "block:<i>", "final_layer", "none"). π0.5: "adarms_cond" (added to the time MLP's output, the vector
  /// every adaRMS regresses from) or "time_mlp_input" (added to the sinusoid before the time MLP).
  std::vector<std::string> injection = {"all_blocks", "final_layer"};
  std::string embodiment_tag;
  int embodiment_id = -1;
  std::string quantization;  ///< the scheme in words
  Normalization normalization;
  std::string normalization_json;  ///< for writing: the embodiment's statistics.json entry as JSON (not kept on parse)
  std::string source_path, source_sha256;
};

/// An opened device model: its tensors (memory-mapped) and its parsed metadata.
struct DeviceModel {
  std::unique_ptr<Checkpoint> tensors;
  DeviceModelInfo info;
  std::string path;
};

/// True when `file` is a pointact device model (one file with "pointact" metadata), not a checkpoint.
bool is_device_model(const Checkpoint& file);
/// Opens `path` and parses its metadata; every dimension range-checked.
Status open_device_model(const std::string& path, DeviceModel* out);
/// Parses the "pointact" metadata JSON (`where` names it in messages).
Status parse_device_model_metadata(const std::string& json, const std::string& where, DeviceModelInfo* out);
/// Parses GR00T statistics (one embodiment's entry of statistics.json, JSON or YAML) into *out.
Status parse_normalization(const std::string& statistics_json, Normalization* out);
/// Statistics a tick can use: min and max lists of one length, every value finite and within ±1e6,
/// min <= max (equal: a constant dimension). The parsers apply the same rule with the file's key names.
Status check_normalization(const Normalization& n);
/// The "pointact" metadata JSON for `info` (the inverse of parse_device_model_metadata).
std::string device_model_metadata(const DeviceModelInfo& info);
/// Dimensions in a sane range before anything is sized from them.
Status check_head_dims(const HeadDims& d, const std::string& where);
Status check_pi05_dims(const Pi05Dims& d, const std::string& where);

}  // namespace pointact::models
