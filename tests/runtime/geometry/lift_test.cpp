#include "pointact/geometry/lift.h"

#include <gtest/gtest.h>

#include <limits>

#include "pointact/geometry/self_check.h"
#include "test_intrinsics.h"

namespace pointact::geometry {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Isometry3d example_T_base_cam() {
  // Camera 0.6 m above the table, looking down and forward, as in the paper's front view.
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-2.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return make_transform(R, Eigen::Vector3d(0.45, -0.20, 0.60));
}

struct PlaneScene {
  Intrinsics k;
  Eigen::Vector3d n_cam = Eigen::Vector3d(0.1, -0.5, 1.0).normalized();
  double offset_m = 0.75;
  double scale_m = 0.0001;
  std::vector<std::uint16_t> depth;
  explicit PlaneScene(const Intrinsics& intrinsics) : k(intrinsics) {
    depth = render_plane_depth(k, n_cam, offset_m, scale_m);
  }
  DepthImageView view() const { return {depth.data(), k.width, k.height, k.width, scale_m}; }
};

// Worst base-frame error (mm) lifting a grid of pixels offset by (du, dv) from pixel centres.
double worst_plane_error_mm(const testing::NamedIntrinsics& m, double du, double dv, int* lifted) {
  const Isometry3d T_base_cam = example_T_base_cam();
  const PlaneScene scene(m.k);
  double worst_mm = 0;
  *lifted = 0;
  for (int v = 10; v < m.k.height - 10; v += 23) {
    for (int u = 10; u < m.k.width - 10; u += 29) {
      const Eigen::Vector2d uv(u + du, v + dv);
      LiftResult r;
      if (lift(uv, scene.view(), m.k, T_base_cam, RobustDepthParams{}, &r) != GeomStatus::kOk) return 1e9;
      Eigen::Vector3d truth_cam;
      if (!plane_point_at_pixel(m.k, uv, scene.n_cam, scene.offset_m, &truth_cam)) return 1e9;
      worst_mm = std::max(worst_mm, 1000 * (r.p_base_m - T_base_cam * truth_cam).norm());
      EXPECT_LE((r.p_base_m - T_base_cam * r.p_cam_m).norm(), 1e-12);
      ++*lifted;
    }
  }
  return worst_mm;
}

TEST(Lift, RecoversPlanePointsInBaseFrameForEveryModel) {
  for (const auto& m : testing::invertible_models()) {
    int n = 0;
    EXPECT_LE(worst_plane_error_mm(m, 0, 0, &n), 0.5) << m.name;
    EXPECT_GT(n, 300);
  }
}

TEST(Lift, SubPixelPointsStayWithinHalfAPixelOfDepthSlope) {
  // Depth is read at the nearest pixel, the ray through the exact sub-pixel point: on this plane
  // (about 1.5 mm of depth per pixel) the bound is the slope over half a pixel.
  for (const auto& m : testing::invertible_models()) {
    int n = 0;
    EXPECT_LE(worst_plane_error_mm(m, 0.3, -0.2, &n), 1.5) << m.name;
    EXPECT_LE(worst_plane_error_mm(m, -0.49, 0.49, &n), 1.5) << m.name;
  }
}

TEST(Lift, MatchesThePapersPinholeFormula) {
  // p_cam = z·K⁻¹[u v 1]ᵀ, p_t = R·p_cam + t (method.md §1.2) for a camera without distortion.
  const Intrinsics k = testing::d435_color(DistortionModel::kNone);
  std::vector<std::uint16_t> depth(static_cast<std::size_t>(k.width) * k.height, 900);
  const DepthImageView view{depth.data(), k.width, k.height, k.width, 0.001};
  const Isometry3d T = example_T_base_cam();
  LiftResult r;
  ASSERT_EQ(lift(Eigen::Vector2d(400, 100), view, k, T, RobustDepthParams{}, &r), GeomStatus::kOk);
  const Eigen::Vector3d p_cam((400 - k.ppx) * 0.9 / k.fx, (100 - k.ppy) * 0.9 / k.fy, 0.9);
  EXPECT_LE((r.p_base_m - (T.linear() * p_cam + T.translation())).norm(), 1e-12);
}

TEST(Lift, BadInputsGiveSpecificStatus) {
  const Intrinsics k = testing::d435_color(DistortionModel::kBrownConrady, {-0.05, 0.06, 0, 0, 0});
  const PlaneScene scene(k);
  const Isometry3d T = example_T_base_cam();
  LiftResult r;
  const RobustDepthParams p;
  EXPECT_EQ(lift(Eigen::Vector2d(kNaN, 10), scene.view(), k, T, p, &r), GeomStatus::kNonFinite);
  EXPECT_EQ(lift(Eigen::Vector2d(-3, 10), scene.view(), k, T, p, &r), GeomStatus::kOutsideImage);
  EXPECT_EQ(lift(Eigen::Vector2d(100, 480), scene.view(), k, T, p, &r), GeomStatus::kOutsideImage);
  EXPECT_EQ(lift(Eigen::Vector2d(639.6, 10), scene.view(), k, T, p, &r), GeomStatus::kOutsideImage);
  EXPECT_EQ(lift(Eigen::Vector2d(1, 240), scene.view(), k, T, p, &r), GeomStatus::kWindowOutsideImage);

  std::vector<std::uint16_t> zeros(scene.depth.size(), 0);
  const DepthImageView empty{zeros.data(), k.width, k.height, k.width, 0.001};
  EXPECT_EQ(lift(Eigen::Vector2d(320, 240), empty, k, T, p, &r), GeomStatus::kNoValidDepth);

  Intrinsics bad = k;
  bad.ppx = kNaN;
  EXPECT_EQ(lift(Eigen::Vector2d(320, 240), scene.view(), bad, T, p, &r), GeomStatus::kInvalidIntrinsics);

  Intrinsics other_size = k;
  other_size.width = 848;
  EXPECT_EQ(lift(Eigen::Vector2d(320, 240), scene.view(), other_size, T, p, &r), GeomStatus::kSizeMismatch);

  Isometry3d T_nan = T;
  T_nan.translation().x() = kNaN;
  EXPECT_EQ(lift(Eigen::Vector2d(320, 240), scene.view(), k, T_nan, p, &r), GeomStatus::kNonFinite);
}

TEST(NormalizedToPixel, MapsTheVlmRangeOntoTheImageEdges) {
  Eigen::Vector2d uv;
  ASSERT_EQ(normalized_to_pixel(500, 500, 640, 480, &uv), GeomStatus::kOk);
  EXPECT_DOUBLE_EQ(uv.x(), 319.5);
  EXPECT_DOUBLE_EQ(uv.y(), 239.5);
  ASSERT_EQ(normalized_to_pixel(0, 1000, 640, 480, &uv), GeomStatus::kOk);
  EXPECT_DOUBLE_EQ(uv.x(), 0.0) << "clamped to the first pixel centre";
  EXPECT_DOUBLE_EQ(uv.y(), 479.0) << "clamped to the last pixel centre";
  ASSERT_EQ(normalized_to_pixel(250, 125, 848, 480, &uv), GeomStatus::kOk);
  EXPECT_DOUBLE_EQ(uv.x(), 211.5);
  EXPECT_DOUBLE_EQ(uv.y(), 59.5);
}

TEST(NormalizedToPixel, RejectsPointsOutsideTheRange) {
  Eigen::Vector2d uv;
  EXPECT_EQ(normalized_to_pixel(-1, 10, 640, 480, &uv), GeomStatus::kOutsideImage);
  EXPECT_EQ(normalized_to_pixel(10, 1000.5, 640, 480, &uv), GeomStatus::kOutsideImage);
  EXPECT_EQ(normalized_to_pixel(kNaN, 10, 640, 480, &uv), GeomStatus::kNonFinite);
  EXPECT_EQ(normalized_to_pixel(10, 10, 0, 480, &uv), GeomStatus::kInvalidParams);
}

}  // namespace
}  // namespace pointact::geometry
