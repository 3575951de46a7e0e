// A self-contained check of the geometry chain on synthetic data, run by `pointactd --self-check` so a
// freshly flashed robot computer proves its camera math before it is trusted with motion.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::geometry {

/// z16 image of the plane {p : n_cam · p = offset_m} (camera frame) seen through `intrinsics`:
/// raw = round(Z / depth_scale_m), 0 where the ray misses the plane. Row stride = width.
std::vector<std::uint16_t> render_plane_depth(const Intrinsics& intrinsics, const Eigen::Vector3d& n_cam,
                                              double offset_m, double depth_scale_m);

/// The exact camera-frame intersection of pixel uv's ray with that plane (for ground truth).
bool plane_point_at_pixel(const Intrinsics& intrinsics, const Eigen::Vector2d& uv_px, const Eigen::Vector3d& n_cam,
                          double offset_m, Eigen::Vector3d* p_cam_m);

struct SelfCheckReport {
  bool ok = false;
  std::vector<std::string> lines;  ///< human-readable results, one per check
};

/// Round trips every distortion model over the image and lifts a tilted plane through a known T_base_cam.
SelfCheckReport run_geometry_self_check();

}  // namespace pointact::geometry
