// GR00T's state and action normalisation as the tick applies it: state min-max to [-1, 1] on the way in,
// the inverse on actions on the way out (gr00t-n1.6-action-head.md §3). The statistics themselves are
// part of the device model (models/device_model.h reads them).
#pragma once

#include "pointact/models/device_model.h"

namespace pointact::pipeline {

using models::Normalization;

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
