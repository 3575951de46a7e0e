// Rigid transforms. Naming: T_A_B maps points expressed in frame B to frame A (p_A = T_A_B * p_B);
// the runtime needs one extrinsic, T_base_cam (camera frame to robot base frame).
#pragma once

#include <Eigen/Geometry>

namespace pointact::geometry {

using Isometry3d = Eigen::Isometry3d;

/// True when R is orthonormal with determinant +1 within `tolerance` (max abs entry of RᵀR − I).
bool is_rotation(const Eigen::Matrix3d& R, double tolerance = 1e-6);

/// From rs2_extrinsics: rotation[9] is COLUMN-major (R(i, j) = rotation[3j + i]), translation in metres.
/// Reading it row-major (as cv::Mat(3, 3, CV_32F, rotation) does) silently yields Rᵀ.
Isometry3d from_rs2_extrinsics(const float rotation[9], const float translation_m[3]);

/// Builds a transform from a row-major rotation and a translation in metres.
Isometry3d make_transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_m);

}  // namespace pointact::geometry
