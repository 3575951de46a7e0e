#include "pointact/geometry/camera_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_intrinsics.h"

namespace pointact::geometry {
namespace {

using testing::d435_color;
using testing::invertible_models;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every 4th pixel coordinate plus the last one, so edges and corners are covered.
std::vector<int> grid(int size) {
  std::vector<int> g;
  for (int i = 0; i < size; i += 4) g.push_back(i);
  if (g.back() != size - 1) g.push_back(size - 1);
  return g;
}

TEST(CameraModel, DeprojectProjectRoundTripCoversWholeImageForEveryModel) {
  for (const auto& m : invertible_models()) {
    double worst = 0;
    int points = 0;
    for (int v : grid(m.k.height)) {
      for (int u : grid(m.k.width)) {
        for (double depth_m : {0.3, 1.7}) {
          Eigen::Vector3d p;
          ASSERT_EQ(deproject(m.k, Eigen::Vector2d(u, v), depth_m, &p), GeomStatus::kOk)
              << m.name << " " << u << "," << v;
          EXPECT_DOUBLE_EQ(p.z(), depth_m) << "depth is Z, not range along the ray";
          Eigen::Vector2d back;
          ASSERT_EQ(project(m.k, p, &back), GeomStatus::kOk);
          worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
          ++points;
        }
      }
    }
    EXPECT_LE(worst, 1e-3) << m.name;
    EXPECT_GT(points, 38000) << m.name;
  }
}

TEST(CameraModel, ProjectDeprojectRoundTripFromPoints) {
  for (const auto& m : invertible_models()) {
    for (double x = -0.45; x <= 0.45; x += 0.05) {
      for (double y = -0.35; y <= 0.35; y += 0.05) {
        const Eigen::Vector3d p(x * 1.3, y * 1.3, 1.3);
        Eigen::Vector2d uv;
        ASSERT_EQ(project(m.k, p, &uv), GeomStatus::kOk);
        Eigen::Vector3d q;
        ASSERT_EQ(deproject(m.k, uv, 1.3, &q), GeomStatus::kOk) << m.name;
        EXPECT_LE((q - p).norm(), 1e-5) << m.name;
      }
    }
  }
}

TEST(CameraModel, ProjectionMatchesValuesComputedFromTheSdkFormulas) {
  // Expected pixels computed outside this code base (Python, straight from camera.md §1's formulas) for
  // p = (0.31, −0.17, 0.9) m, so a consistent mistake in both directions (say swapped p1/p2) fails here.
  const Eigen::Vector3d p(0.31, -0.17, 0.9);
  const std::array<double, 5> brown{-0.055, 0.065, 0.004, -0.003, -0.02};
  struct Case {
    DistortionModel model;
    std::array<double, 5> coeffs;
    double u, v;
  };
  const Case cases[] = {
      {DistortionModel::kBrownConrady, brown, 522.6729268927148, 124.03174525211455},
      {DistortionModel::kInverseBrownConrady, brown, 522.6834753988674, 124.02597717430234},
      {DistortionModel::kFTheta, {0.92, 0, 0, 0, 0}, 530.9130323801969, 119.30402428732764},
      {DistortionModel::kKannalaBrandt4, {-0.0074, 0.0414, -0.0386, 0.0068, 0}, 515.1796121502556, 127.90728913129622},
  };
  for (const Case& c : cases) {
    Eigen::Vector2d uv;
    ASSERT_EQ(project(d435_color(c.model, c.coeffs), p, &uv), GeomStatus::kOk);
    EXPECT_NEAR(uv.x(), c.u, 1e-9) << model_name(c.model);
    EXPECT_NEAR(uv.y(), c.v, 1e-9) << model_name(c.model);
  }
}

TEST(CameraModel, PinholeMatchesTheClosedForm) {
  const Intrinsics k = d435_color(DistortionModel::kNone);
  Eigen::Vector2d uv;
  ASSERT_EQ(project(k, Eigen::Vector3d(0.1, -0.05, 0.8), &uv), GeomStatus::kOk);
  EXPECT_NEAR(uv.x(), 612.405 * 0.125 + 314.251, 1e-12);
  EXPECT_NEAR(uv.y(), 610.649 * -0.0625 + 237.778, 1e-12);
}

TEST(CameraModel, InverseBrownConradyDiffersFromBrownConradyOnlyThroughTangentialTerms) {
  const std::array<double, 5> radial{-0.055, 0.065, 0, 0, -0.02};
  const std::array<double, 5> full{-0.055, 0.065, 0.004, -0.003, -0.02};
  const Eigen::Vector3d p(0.3, 0.2, 1.0);
  Eigen::Vector2d a, b;
  ASSERT_EQ(project(d435_color(DistortionModel::kBrownConrady, radial), p, &a), GeomStatus::kOk);
  ASSERT_EQ(project(d435_color(DistortionModel::kInverseBrownConrady, radial), p, &b), GeomStatus::kOk);
  EXPECT_NEAR((a - b).norm(), 0, 1e-12);
  ASSERT_EQ(project(d435_color(DistortionModel::kBrownConrady, full), p, &a), GeomStatus::kOk);
  ASSERT_EQ(project(d435_color(DistortionModel::kInverseBrownConrady, full), p, &b), GeomStatus::kOk);
  EXPECT_GT((a - b).norm(), 1e-4);
}

TEST(CameraModel, ModifiedBrownConradyProjectsLikeInverseButCannotDeproject) {
  const std::array<double, 5> c{-0.055, 0.065, 0.004, -0.003, -0.02};
  const Eigen::Vector3d p(0.3, 0.2, 1.0);
  Eigen::Vector2d a, b;
  ASSERT_EQ(project(d435_color(DistortionModel::kModifiedBrownConrady, c), p, &a), GeomStatus::kOk);
  ASSERT_EQ(project(d435_color(DistortionModel::kInverseBrownConrady, c), p, &b), GeomStatus::kOk);
  EXPECT_EQ(a, b);
  Eigen::Vector3d q;
  EXPECT_EQ(deproject(d435_color(DistortionModel::kModifiedBrownConrady, c), a, 1.0, &q),
            GeomStatus::kUnsupportedModel);
}

TEST(CameraModel, StrongDistortionThatDoesNotConvergeIsReportedNotReturned) {
  // Fixed-point undistortion with the SDK's 10 iterations diverges for this barrel distortion
  // at the corner; the caller must be told rather than handed a wrong ray.
  const Intrinsics k = d435_color(DistortionModel::kBrownConrady, {-0.9, 0.9, 0, 0, 0.5});
  Eigen::Vector3d p;
  EXPECT_EQ(deproject(k, Eigen::Vector2d(0, 0), 1.0, &p), GeomStatus::kNotConverged);
  EXPECT_EQ(deproject(k, Eigen::Vector2d(314, 238), 1.0, &p), GeomStatus::kOk);
}

TEST(CameraModel, NaNIntrinsicsAreRejected) {
  Intrinsics k = d435_color(DistortionModel::kBrownConrady);
  k.fx = kNaN;
  Eigen::Vector3d p;
  Eigen::Vector2d uv;
  EXPECT_EQ(validate_intrinsics(k), GeomStatus::kInvalidIntrinsics);
  EXPECT_EQ(deproject(k, Eigen::Vector2d(10, 10), 1.0, &p), GeomStatus::kInvalidIntrinsics);
  EXPECT_EQ(project(k, Eigen::Vector3d(0, 0, 1), &uv), GeomStatus::kInvalidIntrinsics);
  k = d435_color(DistortionModel::kBrownConrady);
  k.coeffs[2] = kNaN;
  EXPECT_EQ(validate_intrinsics(k), GeomStatus::kInvalidIntrinsics);
  k = d435_color(DistortionModel::kNone);
  k.fy = -1;
  EXPECT_EQ(validate_intrinsics(k), GeomStatus::kInvalidIntrinsics);
  k = d435_color(DistortionModel::kNone);
  k.width = 0;
  EXPECT_EQ(validate_intrinsics(k), GeomStatus::kInvalidIntrinsics);
  k = d435_color(DistortionModel::kNone);
  k.model = static_cast<DistortionModel>(9);
  EXPECT_EQ(validate_intrinsics(k), GeomStatus::kInvalidIntrinsics);
}

TEST(CameraModel, BadPointsAndPixelsGiveSpecificStatus) {
  const Intrinsics k = d435_color(DistortionModel::kBrownConrady, {-0.05, 0.06, 0, 0, 0});
  Eigen::Vector2d uv;
  Eigen::Vector3d p;
  EXPECT_EQ(project(k, Eigen::Vector3d(0, 0, -1), &uv), GeomStatus::kBehindCamera);
  EXPECT_EQ(project(k, Eigen::Vector3d(0, 0, 0), &uv), GeomStatus::kBehindCamera);
  EXPECT_EQ(project(k, Eigen::Vector3d(kNaN, 0, 1), &uv), GeomStatus::kNonFinite);
  EXPECT_EQ(deproject(k, Eigen::Vector2d(kNaN, 3), 1.0, &p), GeomStatus::kNonFinite);
  EXPECT_EQ(deproject(k, Eigen::Vector2d(3, 3), kNaN, &p), GeomStatus::kNonFinite);
  EXPECT_EQ(deproject(k, Eigen::Vector2d(3, 3), 0.0, &p), GeomStatus::kNoValidDepth);
}

TEST(CameraModel, ModelNamesRoundTrip) {
  for (int i = 0; i <= 5; ++i) {
    const auto m = static_cast<DistortionModel>(i);
    const auto back = model_from_name(model_name(m));
    ASSERT_TRUE(back.has_value()) << i;
    EXPECT_EQ(*back, m);
  }
  EXPECT_FALSE(model_from_name("plumb_bob").has_value());
}

}  // namespace
}  // namespace pointact::geometry
