// GR00T's state and action normalisation, read from the device model's metadata (the embodiment's
// statistics.json entry): state min-max to [-1, 1] on the way in, the inverse on actions on the way out
// (gr00t-n1.6-action-head.md §3). Keys are concatenated in the order the statistics list them.
#pragma once

#include <string>
#include <vector>

#include "pointact/core/status.h"

namespace pointact::pipeline {

struct Normalization {
  std::vector<double> state_min, state_max;    ///< one entry per raw state dimension
  std::vector<double> action_min, action_max;  ///< one entry per raw action dimension
};

/// Parses the "pointact" metadata JSON of a device model.
Status parse_normalization(const std::string& metadata_json, Normalization* out);
/// Reads it from a device model file.
Status load_normalization(const std::string& model_path, Normalization* out);

/// x in raw units → [-1, 1] (clipped); a dimension with max == min maps to 0.
inline double normalize_min_max(double x, double lo, double hi) {
  if (!(hi > lo)) return 0.0;
  const double y = 2.0 * (x - lo) / (hi - lo) - 1.0;
  return y < -1.0 ? -1.0 : (y > 1.0 ? 1.0 : y);
}
/// [-1, 1] (clipped first) → raw units.
inline double unnormalize_min_max(double y, double lo, double hi) {
  const double c = y < -1.0 ? -1.0 : (y > 1.0 ? 1.0 : y);
  return (c + 1.0) / 2.0 * (hi - lo) + lo;
}

}  // namespace pointact::pipeline
