// Synthetic ground truth for calibration: renders a board seen by a camera with known intrinsics
// (any RealSense model) at a known pose, by casting each sub-pixel's ray onto the board plane. Used by the
// tests and `pointact-calib synth` so every command has data whose answer is known.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::calibration {

/// Unit-depth rays of every sub-pixel of a camera, computed once per intrinsics.
struct RayTable {
  geometry::Intrinsics intrinsics;
  int supersample = 3;
  std::vector<Eigen::Vector3f> rays;  ///< height·S × width·S, z = 1 (NaN where deprojection failed)
};
RayTable make_ray_table(const geometry::Intrinsics& intrinsics, int supersample);

struct BoardRenderer {
  BoardSpec board;
  cv::Mat texture;  ///< draw_board() output
  int px_per_square = 0;
};
BoardRenderer make_board_renderer(const BoardSpec& board, int px_per_square = 48);

/// 8-bit grey image of the board at T_cam_board; background grey 160. `noise_sigma` adds Gaussian
/// intensity noise (0–255 scale) from `seed`.
cv::Mat render_board(const BoardRenderer& r, const RayTable& rays, const geometry::Isometry3d& T_cam_board,
                     double noise_sigma = 0.0, unsigned seed = 1);

/// Aligned depth of the board (z16, units of `depth_scale_m`) at each pixel centre; 0 off the board.
cv::Mat render_board_depth(const BoardSpec& board, const geometry::Intrinsics& k,
                           const geometry::Isometry3d& T_cam_board, double depth_scale_m);

}  // namespace pointact::calibration
