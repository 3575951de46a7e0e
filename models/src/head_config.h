// Where a head's configuration comes from, checked before anything is sized from it: a device model's
// parsed metadata, or a GR00T N1.6 checkpoint folder's config.json plus the shapes of its tensors.
#pragma once

#include <string>
#include <vector>

#include "pointact/core/status.h"
#include "pointact/models/device_model.h"
#include "pointact/models/safetensors.h"

namespace pointact::models {

struct HeadSource {
  const Checkpoint* tensors = nullptr;
  std::string where;     ///< the folder or file, for messages
  std::string cfg_path;  ///< where the dimensions came from, for messages
  bool device = false;   ///< a device model (one embodiment, canonical linears)
  HeadDims dims;
  int num_embodiments = 0;  ///< E of the embodiment-specific layers (1 in a device model)
  int embodiment = -1;      ///< the embodiment the weights are sliced to
  std::vector<std::string> injection = {"all_blocks", "final_layer"};  ///< method.md §1.5 default
};

/// `embodiment` −1: the model's own; another id must match it.
Status source_from_device_model(const DeviceModel& model, int embodiment, HeadSource* out);
Status source_from_checkpoint(const Checkpoint& ck, const std::string& dir, int embodiment, HeadSource* out);
/// The dims describe a GR00T N1.6 head, in range, with a valid embodiment and token capacity.
Status check_head_source(const HeadSource& s, int max_vl_tokens);

}  // namespace pointact::models
