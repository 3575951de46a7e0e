// pointact-convert's conversion: a GR00T N1.6 checkpoint folder (plus, optionally, the trained spatial
// MLP from a separate file) into one pointact device model: one embodiment, its statistics, linears
// quantised per channel for int8, the source's SHA-256, a per-linear error report and progress. An
// offline tool's library: pointactd never links it.
#pragma once

#include <string>

#include "pointact/core/status.h"
#include "pointact/models/gr00t_head.h"

namespace pointact::convert {

struct ConvertOptions {
  std::string checkpoint_dir;
  std::string embodiment;  ///< a tag of embodiment_id.json, or its number
  models::Precision precision = models::Precision::kInt8;
  std::string spatial_mlp_path;  ///< "" = the spatial MLP from the checkpoint (if it has one)
  std::string out_path;
  bool progress = true;  ///< a progress bar on stderr, one step per block
};

/// Writes the device model; *report (optional) gets one line per quantised linear with its error and a
/// summary line.
Status convert_checkpoint(const ConvertOptions& options, std::string* report);

struct Pi05ConvertOptions {
  std::string checkpoint_dir;           ///< openpi's PyTorch conversion or LeRobot's pi05 (safetensors + config.json)
  std::string norm_stats_path;          ///< openpi's norm_stats.json; "" = <checkpoint_dir>/norm_stats.json
  std::string embodiment_tag = "pi05";  ///< a name for the robot the checkpoint was fine-tuned on
  models::Precision precision = models::Precision::kInt8;
  std::string spatial_mlp_path;           ///< "" = the spatial MLP from the checkpoint (if it has one)
  std::string injection = "adarms_cond";  ///< or "time_mlp_input": where the checkpoint was trained to add MLP(d)
  std::string out_path;
  bool progress = true;
};

/// A π0.5 checkpoint's action expert into a device model. The statistics are openpi's quantiles (π0.5
/// normalises with q01 / q99): they are stored as the min / max the runtime inverts.
Status convert_pi05_checkpoint(const Pi05ConvertOptions& options, std::string* report);

}  // namespace pointact::convert
