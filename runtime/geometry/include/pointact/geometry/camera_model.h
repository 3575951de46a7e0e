// Projection and deprojection for every RealSense distortion model, following librealsense's
// rs2_project_point_to_pixel / rs2_deproject_pixel_to_point math (see shared/docs/camera.md §1).
// Deviation, on purpose: F-theta deprojection is the exact inverse of F-theta projection (the SDK
// divides by atan(2·tan(ω/2)) where its own projection implies 2·tan(ω/2)).
#pragma once

#include <Eigen/Core>

#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/status.h"

namespace pointact::geometry {

/// Maps a camera-frame point (metres, Z forward) to a pixel. kBehindCamera for Z <= 0.
GeomStatus project(const Intrinsics& intrinsics, const Eigen::Vector3d& p_cam_m, Eigen::Vector2d* uv_px);

/// Maps a pixel and its depth (Z in metres, not range along the ray) to a camera-frame point.
/// Iteration counts are the SDK's (10 for the Brown models, up to 4 Newton steps for KB4); the result is
/// re-projected and kNotConverged returned when it misses the pixel by more than
/// kDeprojectTolerancePx, so a strongly distorted corner never yields a silently wrong point.
GeomStatus deproject(const Intrinsics& intrinsics, const Eigen::Vector2d& uv_px, double depth_m,
                     Eigen::Vector3d* p_cam_m);

inline constexpr double kDeprojectTolerancePx = 1e-3;

}  // namespace pointact::geometry
