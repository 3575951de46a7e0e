// The small world the runtime tests share: a 64 × 48 pinhole camera 0.5 m above the base looking along
// base +x at a flat table 0.8 m away, with a hole of zero depth for u < 12, and the small fixture's
// VL feature size. The node tests replay it over DDS; the pipeline tests feed it directly.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "pointact/geometry/calibration_file.h"

namespace pointact::testing {

inline constexpr int kW = 64, kH = 48;
inline constexpr int kHoleCols = 12;  // u < 12: zero depth
inline constexpr std::uint16_t kTableMm = 800;
inline constexpr int kVlTokens = 10, kVlWidth = 48;  // the small fixture's VL width

inline geometry::Calibration test_calibration() {
  geometry::Calibration c;
  c.camera_name = "test_cam";
  c.color.width = kW;
  c.color.height = kH;
  c.color.fx = c.color.fy = 60.0;
  c.color.ppx = 31.5;
  c.color.ppy = 23.5;
  c.color.model = geometry::DistortionModel::kNone;
  c.depth_scale_m = 0.001;
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera looking along base +x
  c.T_base_cam = geometry::make_transform(R, Eigen::Vector3d(0.0, 0.0, 0.5));
  c.base_extrinsic.method = "manual";
  return c;
}

}  // namespace pointact::testing
