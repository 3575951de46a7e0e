#include "pointact/geometry/rigid_transform.h"

#include <gtest/gtest.h>

namespace pointact::geometry {
namespace {

TEST(RigidTransform, ImportsRealSenseColumnMajorRotation) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  float rotation[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rotation[3 * j + i] = static_cast<float>(R(i, j));  // rs2 layout
  }
  const float t[3] = {0.0146f, -0.00012f, 0.00048f};
  const Isometry3d T = from_rs2_extrinsics(rotation, t);
  EXPECT_LE((T.linear() - R).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_NEAR(T.translation().x(), 0.0146, 1e-7);
  // p_to = R·p_from + t, as rs2_transform_point_to_point.
  const Eigen::Vector3d p(0.1, 0.2, 0.9);
  EXPECT_LE((T * p - (R * p + Eigen::Vector3d(t[0], t[1], t[2]))).norm(), 1e-6);
  // Reading the same array row-major gives the transpose: the bug this function exists to avoid.
  const Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>> wrong(rotation);
  EXPECT_LE((wrong.cast<double>() - R.transpose()).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(RigidTransform, IsRotation) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(is_rotation(R));
  EXPECT_FALSE(is_rotation(-R)) << "determinant -1 is a reflection";
  EXPECT_FALSE(is_rotation(1.01 * R));
  Eigen::Matrix3d nan = R;
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(is_rotation(nan));
}

}  // namespace
}  // namespace pointact::geometry
