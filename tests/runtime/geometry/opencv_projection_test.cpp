// Brown-Conrady projection must agree with OpenCV's projectPoints (plumb_bob), the model most
// calibration tools produce.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "pointact/geometry/camera_model.h"
#include "test_intrinsics.h"

namespace pointact::geometry {
namespace {

TEST(OpenCvAgreement, BrownConradyProjectionMatchesProjectPoints) {
  const std::array<double, 5> coeff_sets[] = {
      {-0.055, 0.065, 0.0008, -0.0006, -0.02}, {0.12, -0.25, -0.002, 0.0015, 0.09}, {0, 0, 0, 0, 0}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.5, 0.5), z(0.2, 3.0);
  for (const auto& c : coeff_sets) {
    const Intrinsics k = testing::d435_color(DistortionModel::kBrownConrady, c);
    std::vector<cv::Point3d> object;
    for (int i = 0; i < 500; ++i) {
      const double zz = z(rng);
      object.emplace_back(xy(rng) * zz, xy(rng) * zz * 0.75, zz);
    }
    const cv::Matx33d K(k.fx, 0, k.ppx, 0, k.fy, k.ppy, 0, 0, 1);
    const std::vector<double> dist(c.begin(), c.end());
    std::vector<cv::Point2d> expected;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, expected);
    double worst = 0;
    for (std::size_t i = 0; i < object.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_EQ(project(k, Eigen::Vector3d(object[i].x, object[i].y, object[i].z), &uv), GeomStatus::kOk);
      worst = std::max(worst, std::hypot(uv.x() - expected[i].x, uv.y() - expected[i].y));
    }
    EXPECT_LE(worst, 1e-9) << "k1=" << c[0];
  }
}

TEST(OpenCvAgreement, BrownConradyDeprojectionMatchesUndistortPoints) {
  const Intrinsics k = testing::d435_color(DistortionModel::kBrownConrady, {-0.055, 0.065, 0.0008, -0.0006, -0.02});
  const cv::Matx33d K(k.fx, 0, k.ppx, 0, k.fy, k.ppy, 0, 0, 1);
  const std::vector<double> dist(k.coeffs.begin(), k.coeffs.end());
  std::vector<cv::Point2d> pixels;
  for (int v = 0; v < k.height; v += 40) {
    for (int u = 0; u < k.width; u += 40) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> normalized;
  // Same iteration as the SDK's (camera.md §1): 10 fixed-point steps, no early stop.
  cv::undistortPoints(pixels, normalized, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 10, 0));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    Eigen::Vector3d p;
    ASSERT_EQ(deproject(k, Eigen::Vector2d(pixels[i].x, pixels[i].y), 1.0, &p), GeomStatus::kOk);
    EXPECT_NEAR(p.x(), normalized[i].x, 1e-9);
    EXPECT_NEAR(p.y(), normalized[i].y, 1e-9);
  }
}

}  // namespace
}  // namespace pointact::geometry
