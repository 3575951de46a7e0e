#include "pointact/geometry/robust_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace pointact::geometry {
namespace {

struct Image {
  int width = 64, height = 48;
  std::vector<std::uint16_t> raw;
  explicit Image(std::uint16_t fill = 0) : raw(static_cast<std::size_t>(width) * height, fill) {}
  std::uint16_t& at(int u, int v) { return raw[static_cast<std::size_t>(v) * width + u]; }
  DepthImageView view(double scale = 0.001) const { return {raw.data(), width, height, width, scale}; }
};

// A gently sloped surface around 800 mm so the median is not trivially a constant.
Image sloped() {
  Image img;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) img.at(u, v) = static_cast<std::uint16_t>(800 + (u - 32) / 4 + (v - 24) / 6);
  }
  return img;
}

// The window's pixels in a fixed random order, so "30 %" means 30 % of this window.
std::vector<std::pair<int, int>> shuffled_window(int u, int v, int window, unsigned seed) {
  std::vector<std::pair<int, int>> px;
  for (int dv = -window / 2; dv <= window / 2; ++dv) {
    for (int du = -window / 2; du <= window / 2; ++du) px.emplace_back(u + du, v + dv);
  }
  std::mt19937 rng(seed);
  std::shuffle(px.begin(), px.end(), rng);
  return px;
}

TEST(RobustDepth, MedianOfCleanWindow) {
  const Image img = sloped();
  RobustDepth d;
  ASSERT_EQ(robust_depth_at(img.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kOk);
  EXPECT_NEAR(d.depth_m, 0.800, 1e-9);
  EXPECT_EQ(d.window_count, 49);
  EXPECT_EQ(d.valid_count, 49);
  EXPECT_DOUBLE_EQ(d.valid_fraction, 1.0);
}

TEST(RobustDepth, KeepsItsAnswerWithThirtyPercentHoles) {
  const Image clean = sloped();
  RobustDepth ref;
  ASSERT_EQ(robust_depth_at(clean.view(), 32, 24, RobustDepthParams{}, &ref), GeomStatus::kOk);
  for (unsigned seed = 0; seed < 20; ++seed) {
    Image img = sloped();
    const auto px = shuffled_window(32, 24, 7, seed);
    const int holes = static_cast<int>(0.3 * px.size());  // 14 of 49
    for (int i = 0; i < holes; ++i) img.at(px[i].first, px[i].second) = 0;
    RobustDepth d;
    ASSERT_EQ(robust_depth_at(img.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kOk) << seed;
    EXPECT_EQ(d.valid_count, 49 - holes);
    EXPECT_NEAR(d.depth_m, ref.depth_m, 0.0015) << seed;  // within the surface's own 1-unit slope
  }
}

TEST(RobustDepth, KeepsItsAnswerWithTenPercentOutliers) {
  const Image clean = sloped();
  RobustDepth ref;
  ASSERT_EQ(robust_depth_at(clean.view(), 32, 24, RobustDepthParams{}, &ref), GeomStatus::kOk);
  for (unsigned seed = 0; seed < 20; ++seed) {
    Image img = sloped();
    const auto px = shuffled_window(32, 24, 7, seed);
    const int outliers = static_cast<int>(std::lround(0.1 * static_cast<double>(px.size())));  // 5 of 49
    // Far background and near foreground (object-edge mixing), all on one side to bias a mean.
    for (int i = 0; i < outliers; ++i) img.at(px[i].first, px[i].second) = (i % 2) ? 2400 : 4000;
    RobustDepth d;
    ASSERT_EQ(robust_depth_at(img.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kOk) << seed;
    EXPECT_EQ(d.inlier_count, 49 - outliers) << "MAD rejects exactly the outliers";
    EXPECT_NEAR(d.depth_m, ref.depth_m, 0.0015) << seed;
  }
}

TEST(RobustDepth, ZeroDepthEverywhereIsNoValidDepth) {
  const Image img(0);
  RobustDepth d;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kNoValidDepth);
  EXPECT_EQ(d.valid_count, 0);
}

TEST(RobustDepth, TooFewValidPixelsIsLowCoverage) {
  Image img = sloped();
  const auto px = shuffled_window(32, 24, 7, 3);
  for (int i = 0; i < 30; ++i) img.at(px[i].first, px[i].second) = 0;  // 19/49 valid < 0.5
  RobustDepth d;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kLowCoverage);
  EXPECT_EQ(d.valid_count, 19);
  RobustDepthParams lenient;
  lenient.min_valid_fraction = 0.3;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, lenient, &d), GeomStatus::kOk);
}

TEST(RobustDepth, WindowAtTheBorder) {
  const Image img = sloped();
  RobustDepth d;
  EXPECT_EQ(robust_depth_at(img.view(), 1, 24, RobustDepthParams{}, &d), GeomStatus::kWindowOutsideImage);
  EXPECT_EQ(robust_depth_at(img.view(), 32, 47, RobustDepthParams{}, &d), GeomStatus::kWindowOutsideImage);
  EXPECT_EQ(robust_depth_at(img.view(), 3, 3, RobustDepthParams{}, &d), GeomStatus::kOk) << "7x7 fits exactly";
  RobustDepthParams clip;
  clip.clip_window_at_border = true;
  ASSERT_EQ(robust_depth_at(img.view(), 0, 0, clip, &d), GeomStatus::kOk);
  EXPECT_EQ(d.window_count, 16) << "clipped to the 4x4 in-image corner";
}

TEST(RobustDepth, PixelOutsideImage) {
  const Image img = sloped();
  RobustDepth d;
  for (auto [u, v] : {std::pair{-1, 5}, {5, -1}, {64, 5}, {5, 48}}) {
    EXPECT_EQ(robust_depth_at(img.view(), u, v, RobustDepthParams{}, &d), GeomStatus::kOutsideImage);
  }
}

TEST(RobustDepth, OutOfRangeDepth) {
  const Image near(50);  // 5 cm: closer than any D435 can see
  const Image far(60000);
  RobustDepth d;
  EXPECT_EQ(robust_depth_at(near.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kDepthOutOfRange);
  EXPECT_EQ(robust_depth_at(far.view(), 32, 24, RobustDepthParams{}, &d), GeomStatus::kDepthOutOfRange);
  EXPECT_NEAR(d.depth_m, 60.0, 1e-9) << "the value is still reported for diagnostics";
}

TEST(RobustDepth, InvalidParameters) {
  const Image img = sloped();
  RobustDepth d;
  RobustDepthParams p;
  p.window_px = 6;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, p, &d), GeomStatus::kInvalidParams);
  p.window_px = kMaxWindowPx + 2;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, p, &d), GeomStatus::kInvalidParams);
  p = RobustDepthParams{};
  p.min_valid_fraction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, p, &d), GeomStatus::kInvalidParams);
  EXPECT_EQ(robust_depth_at(img.view(0.0), 32, 24, RobustDepthParams{}, &d), GeomStatus::kInvalidParams);
}

TEST(RobustDepth, TooTightMadBoundIsLowCoverageNotAGuess) {
  Image img(0);
  // Two valid values far apart: the median lies between them and a bound below one MAD rejects both.
  img.at(32, 24) = 800;
  img.at(33, 24) = 900;
  RobustDepthParams p;
  p.window_px = 3;
  p.min_valid_fraction = 0.2;
  p.mad_k = 0.5;
  RobustDepth d;
  EXPECT_EQ(robust_depth_at(img.view(), 32, 24, p, &d), GeomStatus::kLowCoverage);
  EXPECT_EQ(d.inlier_count, 0);
}

TEST(RobustDepth, HonoursDepthScale) {
  const Image img(8000);
  RobustDepth d;
  ASSERT_EQ(robust_depth_at(img.view(0.0001), 32, 24, RobustDepthParams{}, &d), GeomStatus::kOk);  // D405 units
  EXPECT_NEAR(d.depth_m, 0.8, 1e-12);
}

}  // namespace
}  // namespace pointact::geometry
