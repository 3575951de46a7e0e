// Reference camera intrinsics with known values: a RealSense D435 colour stream at 640×480
// (shared/docs/camera.md §3). The self-check, the rig's synthetic camera, synthetic calibration data, the
// benchmarks and the tests all use this one definition.
#pragma once

#include <array>

#include "pointact/geometry/intrinsics.h"

namespace pointact::geometry {

/// fx 612.405, fy 610.649, principal point (314.251, 237.778), with the given distortion.
Intrinsics d435_color_640x480(DistortionModel model = DistortionModel::kNone, const std::array<double, 5>& coeffs = {});

}  // namespace pointact::geometry
