// Why a geometry query has no answer. The control path never turns a non-kOk status into motion;
// it reports the status (to_string) on health instead.
#pragma once

#include <cstdint>

namespace pointact::geometry {

enum class GeomStatus : std::uint8_t {
  kOk = 0,
  kNonFinite,           ///< a NaN or infinity in the input
  kInvalidIntrinsics,   ///< intrinsics fail validate_intrinsics()
  kInvalidParams,       ///< e.g. an even or oversized depth window
  kOutsideImage,        ///< the pixel (or VLM point) lies outside the image
  kWindowOutsideImage,  ///< the depth window crosses the image border and clipping is off
  kNoValidDepth,        ///< every depth pixel in the window is 0 (no data)
  kLowCoverage,         ///< too few valid depth pixels in the window
  kDepthOutOfRange,     ///< the robust depth lies outside [min_depth_m, max_depth_m]
  kBehindCamera,        ///< projection of a point with Z <= 0
  kUnsupportedModel,    ///< deprojection through modified Brown-Conrady (the SDK has none either)
  kNotConverged,        ///< iterative undistortion did not reproduce the pixel
  kSizeMismatch,        ///< depth image size differs from the intrinsics it is used with
};

/// Stable, lower-case names ("outside_image", …) used in logs and on the health topic.
const char* to_string(GeomStatus status);

}  // namespace pointact::geometry
