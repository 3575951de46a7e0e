#include "pointact/calibration/depth_check.h"

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "pointact/geometry/camera_model.h"

namespace pointact::calibration {

std::string depth_check(const geometry::Calibration& calib, const cv::Mat& depth_z16, const BoardSpec* board,
                        const geometry::Isometry3d* T_cam_board, DepthCheckResult* out) {
  const geometry::Intrinsics& k = calib.color;
  if (depth_z16.type() != CV_16UC1) return "depth image must be 16-bit single channel (z16)";
  if (depth_z16.cols != k.width || depth_z16.rows != k.height) {
    return "depth image is " + std::to_string(depth_z16.cols) + "x" + std::to_string(depth_z16.rows) +
           ", the calibration's colour stream " + std::to_string(k.width) + "x" + std::to_string(k.height) +
           " (depth must be aligned to colour)";
  }
  cv::Mat roi(depth_z16.size(), CV_8UC1, cv::Scalar(0));
  DepthCheckResult r;
  if (T_cam_board != nullptr && board != nullptr) {
    std::vector<cv::Point> poly;
    // Inset by half a square: the board's edge pixels mix board and background depth.
    const double m = 0.5 * board->square_m;
    for (const auto& [x, y] : {std::pair{m, m},
                               {board->width_m() - m, m},
                               {board->width_m() - m, board->height_m() - m},
                               {m, board->height_m() - m}}) {
      Eigen::Vector2d uv;
      if (geometry::project(k, *T_cam_board * Eigen::Vector3d(x, y, 0), &uv) != geometry::GeomStatus::kOk) {
        return "the board outline does not project into the image";
      }
      poly.emplace_back(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
    }
    cv::fillConvexPoly(roi, poly, cv::Scalar(255));
    r.have_board = true;
  } else {
    cv::rectangle(roi, cv::Rect(k.width / 4, k.height / 4, k.width / 2, k.height / 2), cv::Scalar(255), cv::FILLED);
  }
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector3d> rays;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      if (roi.at<std::uint8_t>(v, u) == 0) continue;
      ++r.roi_pixels;
      const std::uint16_t z = depth_z16.at<std::uint16_t>(v, u);
      if (z == 0) continue;
      Eigen::Vector3d p;
      if (geometry::deproject(k, Eigen::Vector2d(u, v), z * calib.depth_scale_m, &p) != geometry::GeomStatus::kOk)
        continue;
      pts.push_back(p);
      rays.push_back(p / p.z());
    }
  }
  r.valid_pixels = static_cast<int>(pts.size());
  r.fill_rate = r.roi_pixels > 0 ? static_cast<double>(r.valid_pixels) / r.roi_pixels : 0.0;
  if (pts.size() < 100) {
    return "only " + std::to_string(pts.size()) + " valid depth pixels in the region (fill rate " +
           std::to_string(static_cast<int>(100 * r.fill_rate)) + " %): no plane to fit";
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) S += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (n.dot(c) < 0) n = -n;
  double sq = 0;
  for (const auto& p : pts) sq += std::pow(n.dot(p - c), 2);
  r.plane_rms_mm = 1e3 * std::sqrt(sq / static_cast<double>(pts.size()));
  r.plane_distance_m = n.dot(c);
  if (r.have_board) {
    const Eigen::Vector3d nb = T_cam_board->rotation().col(2), pb = T_cam_board->translation();
    double bias = 0, sq_b = 0, ratio = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double d =
          nb.dot(pts[i] - pb) * (nb.dot(pb) > 0 ? 1.0 : -1.0);  // + = behind the board, seen from the camera
      bias += d;
      sq_b += d * d;
      const double lambda = nb.dot(pb) / nb.dot(rays[i]);  // board plane depth (z) along this pixel's ray
      ratio += pts[i].z() / lambda;
    }
    r.bias_mm = 1e3 * bias / static_cast<double>(pts.size());
    r.rms_to_board_mm = 1e3 * std::sqrt(sq_b / static_cast<double>(pts.size()));
    r.scale_ratio = ratio / static_cast<double>(pts.size());
  }
  *out = r;
  return "";
}

}  // namespace pointact::calibration
