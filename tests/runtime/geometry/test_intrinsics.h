// D435-like intrinsics for every distortion model, shared by the geometry tests.
#pragma once

#include <vector>

#include "pointact/geometry/intrinsics.h"

namespace pointact::geometry::testing {

inline Intrinsics d435_color(DistortionModel model, std::array<double, 5> coeffs = {}) {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 612.405;
  k.fy = 610.649;
  k.ppx = 314.251;
  k.ppy = 237.778;
  k.model = model;
  k.coeffs = coeffs;
  return k;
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
