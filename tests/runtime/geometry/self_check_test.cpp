#include "pointact/geometry/self_check.h"

#include <gtest/gtest.h>

namespace pointact::geometry {
namespace {

TEST(SelfCheck, PassesOnACorrectBuildAndReportsEachCheck) {
  const SelfCheckReport r = run_geometry_self_check();
  EXPECT_TRUE(r.ok);
  ASSERT_EQ(r.lines.size(), 6u);  // five round trips + the plane lift
  for (const auto& line : r.lines) EXPECT_EQ(line.rfind("ok", 0), 0u) << line;
}

TEST(SelfCheck, PlaneRendererMarksMissedRaysAsNoData) {
  Intrinsics k;
  k.width = 8;
  k.height = 6;
  k.fx = k.fy = 5;
  k.ppx = 3.5;
  k.ppy = 2.5;
  // The plane y = 0.05 (camera frame) is only hit by rays looking down (v > ppy).
  const auto img = render_plane_depth(k, Eigen::Vector3d::UnitY(), 0.05, 0.001);
  EXPECT_EQ(img[0], 0);
  EXPECT_GT(img[5 * 8 + 3], 0);
}

}  // namespace
}  // namespace pointact::geometry
