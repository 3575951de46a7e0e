// Camera intrinsics from board views (OpenCV calibrateCamera with standard deviations), as RealSense-style
// Brown-Conrady intrinsics for the calibration file, with the figures a user judges the result by; and the ROS
// camera_info YAML format (read and write).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/geometry/intrinsics.h"

namespace pointact::calibration {

struct ViewResult {
  std::string name;
  bool used = false;
  std::string rejected_because;  ///< empty when used
  int corners = 0;
  double rms_px = 0;  ///< this view's reprojection RMS (used views)
};

struct IntrinsicsResult {
  geometry::Intrinsics intrinsics;  ///< model kBrownConrady, coeffs [k1, k2, p1, p2, k3]
  double rms_px = 0;                ///< overall RMS reprojection error
  std::vector<ViewResult> views;
  double std_fx = 0, std_fy = 0, std_ppx = 0, std_ppy = 0;  ///< parameter standard deviations
  std::vector<double> std_coeffs;
  int views_used = 0;
};

/// Calibrates from detections (one per view, names for messages), all of image size `size`. Views with
/// too few corners are rejected, then views whose RMS exceeds max(3 × median, reject_rms_px) are
/// dropped and the calibration repeated once. "" on success, else why there is no result.
std::string calibrate_intrinsics(const BoardSpec& board, const std::vector<BoardDetection>& detections,
                                 const std::vector<std::string>& names, cv::Size size, IntrinsicsResult* out,
                                 double reject_rms_px = 1.0, int min_views = 3);

/// ROS sensor_msgs/CameraInfo YAML (camera_calibration_parsers layout). Writing maps kBrownConrady /
/// kNone to plumb_bob; reading accepts plumb_bob (5 coefficients) only.
std::string camera_info_yaml(const geometry::Intrinsics& k, const std::string& camera_name);
std::string parse_camera_info(const std::string& text, const std::string& file, geometry::Intrinsics* out,
                              std::string* camera_name);

}  // namespace pointact::calibration
