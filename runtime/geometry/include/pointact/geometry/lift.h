// The paper's lift: a grounded pixel plus aligned depth, the camera's intrinsics and T_base_cam give the
// target point in the robot base frame. Also the VLM's normalised [0, 1000] coordinates to pixels.
#pragma once

#include <Eigen/Core>

#include "pointact/geometry/camera_model.h"
#include "pointact/geometry/depth_image.h"
#include "pointact/geometry/rigid_transform.h"
#include "pointact/geometry/robust_depth.h"

namespace pointact::geometry {

struct LiftResult {
  Eigen::Vector3d p_base_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_cam_m = Eigen::Vector3d::Zero();
  RobustDepth depth;
};

/// Lifts pixel `uv_px` (continuous coordinates, pixel centres at integers) through `depth_aligned`,
/// which must have the intrinsics' size. The depth is looked up at the nearest pixel.
GeomStatus lift(const Eigen::Vector2d& uv_px, const DepthImageView& depth_aligned, const Intrinsics& intrinsics,
                const Isometry3d& T_base_cam, const RobustDepthParams& params, LiftResult* out);

/// VLM point normalised to [0, 1000] (Qwen-VL convention: 0 = the image's left/top edge, 1000 = its
/// right/bottom edge) to continuous pixel coordinates in an image of `width` × `height`:
/// u = x / 1000 · width − 0.5, clamped to the outermost pixel centres. Outside [0, 1000]: kOutsideImage.
GeomStatus normalized_to_pixel(double x_norm, double y_norm, int width, int height, Eigen::Vector2d* uv_px);

}  // namespace pointact::geometry
