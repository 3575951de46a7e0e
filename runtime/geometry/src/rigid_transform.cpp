#include "pointact/geometry/rigid_transform.h"

namespace pointact::geometry {

bool is_rotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orth <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

Isometry3d from_rs2_extrinsics(const float rotation[9], const float translation_m[3]) {
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R(i, j) = rotation[3 * j + i];
  }
  return make_transform(R, Eigen::Vector3d(translation_m[0], translation_m[1], translation_m[2]));
}

Isometry3d make_transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_m) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t_m;
  return T;
}

}  // namespace pointact::geometry
