// PNG reports next to the calibration file: what was detected and how well the result fits.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/calibration/handeye.h"
#include "pointact/calibration/intrinsics_calib.h"

namespace pointact::calibration {

/// Up to 6 views with detected corners (green) and the calibrated model's reprojections (red, residuals
/// ×20), then per-view RMS bars. `images` grey or BGR.
bool write_intrinsics_report(const std::string& path, const std::vector<cv::Mat>& images,
                             const std::vector<BoardDetection>& detections, const IntrinsicsResult& result,
                             const std::vector<cv::Mat>& reprojected);
/// Per-sample board scatter bars (suspects red) and the method cross-check in text.
bool write_handeye_report(const std::string& path, const HandEyeResult& result);

}  // namespace pointact::calibration
