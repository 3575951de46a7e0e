#include "pointact/safety/rotation.h"

#include <cmath>

namespace pointact::safety {

Eigen::Quaterniond quaternion_from_rotvec(const double* w) {
  const Eigen::Vector3d v(w[0], w[1], w[2]);
  const double a = v.stableNorm();                                          // no overflow for huge components
  if (!std::isfinite(a)) return Eigen::Quaterniond(std::nan(""), 0, 0, 0);  // callers check finiteness
  return a < 1e-12 ? Eigen::Quaterniond::Identity() : Eigen::Quaterniond(Eigen::AngleAxisd(a, v / a));
}

Eigen::Matrix3d rotation_from_rotvec(const double* w) { return quaternion_from_rotvec(w).toRotationMatrix(); }

Eigen::Vector3d rotvec_from_quaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // the shorter of the two equivalent rotations
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();  // small angle: sin(θ/2) ≈ θ/2
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() / s * angle;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return rotvec_from_quaternion(a.conjugate() * b).norm();
}

}  // namespace pointact::safety
