#include "pointact/calibration/board_render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "pointact/geometry/camera_model.h"

namespace pointact::calibration {

RayTable make_ray_table(const geometry::Intrinsics& intrinsics, int supersample) {
  RayTable t;
  t.intrinsics = intrinsics;
  t.supersample = supersample;
  const int W = intrinsics.width * supersample, H = intrinsics.height * supersample;
  t.rays.resize(static_cast<std::size_t>(W) * H);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      // Sub-pixel centres; pixel centres at integers (RealSense convention), so pixel u covers [u−½, u+½).
      const Eigen::Vector2d uv((x + 0.5) / supersample - 0.5, (y + 0.5) / supersample - 0.5);
      Eigen::Vector3d p;
      const bool ok = geometry::deproject(intrinsics, uv, 1.0, &p) == geometry::GeomStatus::kOk;
      t.rays[static_cast<std::size_t>(y) * W + x] = ok ? p.cast<float>() : Eigen::Vector3f(nan, nan, nan);
    }
  }
  return t;
}

BoardRenderer make_board_renderer(const BoardSpec& board, int px_per_square) {
  return {board, draw_board(board, px_per_square), px_per_square};
}

cv::Mat render_board(const BoardRenderer& r, const RayTable& rays, const geometry::Isometry3d& T_cam_board,
                     double noise_sigma, unsigned seed) {
  const int S = rays.supersample, W = rays.intrinsics.width, H = rays.intrinsics.height;
  const Eigen::Matrix3f R_board_cam = T_cam_board.rotation().transpose().cast<float>();
  const Eigen::Vector3f o = (-(T_cam_board.rotation().transpose() * T_cam_board.translation())).cast<float>();
  const float pps_per_m = static_cast<float>(r.px_per_square / r.board.square_m);
  cv::Mat out(H, W, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma > 0 ? noise_sigma : 1.0);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      int sum = 0;
      for (int sy = 0; sy < S; ++sy) {
        for (int sx = 0; sx < S; ++sx) {
          const Eigen::Vector3f& ray = rays.rays[static_cast<std::size_t>(v * S + sy) * (W * S) + (u * S + sx)];
          int value = 160;
          if (std::isfinite(ray.x())) {
            const Eigen::Vector3f d = R_board_cam * ray;
            if (std::abs(d.z()) > 1e-9f) {
              const float lambda = -o.z() / d.z();
              if (lambda > 0) {
                // Board point → texture pixel (the texture has a one-square margin).
                const float X = (o.x() + lambda * d.x()) * pps_per_m + static_cast<float>(r.px_per_square);
                const float Y = (o.y() + lambda * d.y()) * pps_per_m + static_cast<float>(r.px_per_square);
                const int tx = static_cast<int>(std::floor(X)), ty = static_cast<int>(std::floor(Y));
                if (tx >= 0 && ty >= 0 && tx < r.texture.cols && ty < r.texture.rows)
                  value = r.texture.at<std::uint8_t>(ty, tx);
              }
            }
          }
          sum += value;
        }
      }
      double px = static_cast<double>(sum) / (S * S);
      if (noise_sigma > 0) px += noise(rng);
      out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(std::clamp(std::lround(px), 0L, 255L));
    }
  }
  return out;
}

cv::Mat render_board_depth(const BoardSpec& board, const geometry::Intrinsics& k,
                           const geometry::Isometry3d& T_cam_board, double depth_scale_m) {
  cv::Mat depth(k.height, k.width, CV_16UC1, cv::Scalar(0));
  const Eigen::Vector3d n = T_cam_board.rotation().col(2), p = T_cam_board.translation();
  const geometry::Isometry3d T_board_cam = T_cam_board.inverse();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      Eigen::Vector3d ray;
      if (geometry::deproject(k, Eigen::Vector2d(u, v), 1.0, &ray) != geometry::GeomStatus::kOk) continue;
      const double z = n.dot(p) / n.dot(ray);  // the board plane's depth along this pixel's ray
      const Eigen::Vector3d q = T_board_cam * (z * ray);
      if (z > 0 && q.x() >= 0 && q.y() >= 0 && q.x() <= board.width_m() && q.y() <= board.height_m()) {
        depth.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(z / depth_scale_m));
      }
    }
  }
  return depth;
}

}  // namespace pointact::calibration
