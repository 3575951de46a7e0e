// Pinhole-plus-distortion camera intrinsics with RealSense (rs2_intrinsics) semantics: pixel (0, 0) is
// the centre of the top-left pixel, u right, v down; camera frame X right, Y down, Z forward, metres.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "pointact/geometry/status.h"

namespace pointact::geometry {

/// Values equal rs2_distortion, so a number read from a RealSense dump maps directly.
enum class DistortionModel : std::uint8_t {
  kNone = 0,
  kModifiedBrownConrady = 1,
  kInverseBrownConrady = 2,  ///< current SDK semantics (iterative inverse, SDK >= 2.45)
  kFTheta = 3,
  kBrownConrady = 4,    ///< OpenCV plumb_bob; coeffs [k1, k2, p1, p2, k3]
  kKannalaBrandt4 = 5,  ///< coeffs [k1, k2, k3, k4, unused]
};

struct Intrinsics {
  int width = 0;   ///< pixels
  int height = 0;  ///< pixels
  double fx = 0;   ///< focal length in multiples of the pixel width
  double fy = 0;   ///< focal length in multiples of the pixel height
  double ppx = 0;  ///< principal point, pixels from the left edge's pixel centre
  double ppy = 0;
  DistortionModel model = DistortionModel::kNone;
  std::array<double, 5> coeffs{};
};

/// kOk when every field is finite, sizes and focal lengths are positive and the model is known.
GeomStatus validate_intrinsics(const Intrinsics& intrinsics);

/// "none", "brown_conrady", "inverse_brown_conrady", "modified_brown_conrady", "ftheta",
/// "kannala_brandt4": the names used in calibration files.
const char* model_name(DistortionModel model);
std::optional<DistortionModel> model_from_name(std::string_view name);

}  // namespace pointact::geometry
