// D435-like intrinsics for every distortion model, shared by the geometry tests.
#pragma once

#include <vector>

#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/intrinsics.h"

namespace pointact::geometry::testing {

inline Intrinsics d435_color(DistortionModel model, std::array<double, 5> coeffs = {}) {
  return d435_color_640x480(model, coeffs);
}

struct NamedIntrinsics {
  const char* name;
  Intrinsics k;
};

/// Every model whose deprojection exists, with realistic (non-zero) coefficients.
inline std::vector<NamedIntrinsics> invertible_models() {
  return {
      {"none", d435_color(DistortionModel::kNone)},
      {"brown_conrady", d435_color(DistortionModel::kBrownConrady, {-0.055, 0.065, 0.0008, -0.0006, -0.02})},
      {"inverse_brown_conrady",
       d435_color(DistortionModel::kInverseBrownConrady, {-0.055, 0.065, 0.0008, -0.0006, -0.02})},
      {"ftheta", d435_color(DistortionModel::kFTheta, {0.92, 0, 0, 0, 0})},
      {"kannala_brandt4", d435_color(DistortionModel::kKannalaBrandt4, {-0.0074, 0.0414, -0.0386, 0.0068, 0})},
  };
}

}  // namespace pointact::geometry::testing
