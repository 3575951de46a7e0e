#include "pointact/geometry/status.h"

namespace pointact::geometry {

const char* to_string(GeomStatus status) {
  switch (status) {
    case GeomStatus::kOk:
      return "ok";
    case GeomStatus::kNonFinite:
      return "non_finite_input";
    case GeomStatus::kInvalidIntrinsics:
      return "invalid_intrinsics";
    case GeomStatus::kInvalidParams:
      return "invalid_params";
    case GeomStatus::kOutsideImage:
      return "outside_image";
    case GeomStatus::kWindowOutsideImage:
      return "window_outside_image";
    case GeomStatus::kNoValidDepth:
      return "no_valid_depth";
    case GeomStatus::kLowCoverage:
      return "low_depth_coverage";
    case GeomStatus::kDepthOutOfRange:
      return "depth_out_of_range";
    case GeomStatus::kBehindCamera:
      return "behind_camera";
    case GeomStatus::kUnsupportedModel:
      return "unsupported_distortion_model";
    case GeomStatus::kNotConverged:
      return "undistortion_not_converged";
    case GeomStatus::kSizeMismatch:
      return "size_mismatch";
  }
  return "unknown_status";
}

}  // namespace pointact::geometry
