// Depth sanity check before a run: fits a plane to the depth of a flat surface (the board, or the central
// region of the image) and compares it with the board plane seen in colour, so a wrong depth scale or a
// bad depth-to-colour alignment shows up as bias, scale ratio and RMS; the fill rate shows holes.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "pointact/calibration/board.h"
#include "pointact/geometry/calibration_file.h"

namespace pointact::calibration {

struct DepthCheckResult {
  int roi_pixels = 0, valid_pixels = 0;
  double fill_rate = 0;         ///< valid / ROI
  double plane_rms_mm = 0;      ///< depth points about their own best-fit plane
  double plane_distance_m = 0;  ///< that plane's distance from the camera
  bool have_board = false;
  double bias_mm = 0;  ///< mean signed distance of depth points from the colour board plane (+ = behind)
  double rms_to_board_mm = 0;
  double scale_ratio = 1;  ///< mean depth / board-plane depth along each pixel's ray
};

/// `depth_z16` aligned to colour (CV_16UC1, the calibration's colour size). With `T_cam_board` the ROI is
/// the board's outline and the board plane is compared; without it the central half of the image.
std::string depth_check(const geometry::Calibration& calib, const cv::Mat& depth_z16, const BoardSpec* board,
                        const geometry::Isometry3d* T_cam_board, DepthCheckResult* out);

}  // namespace pointact::calibration
