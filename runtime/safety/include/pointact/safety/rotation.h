// Rotation vectors (axis · angle, the chunk's and the robot state's rotation encoding) to and from
// rotation matrices and quaternions: the one conversion both sides of the action chunk use.
#pragma once

#include <Eigen/Geometry>

namespace pointact::safety {

Eigen::Matrix3d rotation_from_rotvec(const double* w_rad);
/// A non-finite rotation vector gives a quaternion holding NaN (callers check coeffs().allFinite()).
Eigen::Quaterniond quaternion_from_rotvec(const double* w_rad);
Eigen::Vector3d rotvec_from_quaternion(const Eigen::Quaterniond& q);
/// The angle of a⁻¹ b in [0, π].
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace pointact::safety
