#include "pointact/calibration/intrinsics_calib.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <sstream>

namespace pointact::calibration {
namespace {

struct Run {
  double rms = 0;
  cv::Mat K, dist, std_intr, per_view;
};

Run run_opencv(const std::vector<std::vector<cv::Point3f>>& obj, const std::vector<std::vector<cv::Point2f>>& img,
               cv::Size size) {
  Run r;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_extr;
  // Five Brown-Conrady coefficients (RealSense's and ROS plumb_bob's layout); nothing fixed.
  r.rms = cv::calibrateCamera(obj, img, size, r.K, r.dist, rvecs, tvecs, r.std_intr, std_extr, r.per_view, 0,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  return r;
}

}  // namespace

std::string calibrate_intrinsics(const BoardSpec& board, const std::vector<BoardDetection>& detections,
                                 const std::vector<std::string>& names, cv::Size size, IntrinsicsResult* out,
                                 double reject_rms_px, int min_views) {
  if (detections.size() != names.size()) return "internal: detections and names differ in count";
  IntrinsicsResult res;
  // ChArUco views need enough corners to constrain 9 parameters; a chessboard is all or nothing.
  const int min_corners = board.kind == BoardSpec::Kind::kChessboard ? board.corners() : 8;
  std::vector<int> index;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    ViewResult v;
    v.name = names[i];
    v.corners = static_cast<int>(detections[i].ids.size());
    if (!detections[i].found) {
      v.rejected_because = "no board: " + detections[i].problem;
    } else if (v.corners < min_corners) {
      v.rejected_because = std::to_string(v.corners) + " corners (< " + std::to_string(min_corners) + ")";
    } else {
      v.used = true;
      index.push_back(static_cast<int>(i));
    }
    res.views.push_back(v);
  }
  auto solve = [&](Run* run) -> std::string {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (const int i : index) {
      obj.push_back(detections[i].object_m);
      img.push_back(detections[i].image_px);
    }
    if (static_cast<int>(obj.size()) < min_views) {
      return std::to_string(obj.size()) + " usable views of " + std::to_string(detections.size()) + "; at least " +
             std::to_string(min_views) + " needed (see the rejected views)";
    }
    try {
      *run = run_opencv(obj, img, size);
    } catch (const cv::Exception& e) {
      return std::string("OpenCV calibrateCamera failed: ") + e.what();
    }
    for (std::size_t j = 0; j < index.size(); ++j)
      res.views[index[j]].rms_px = run->per_view.at<double>(static_cast<int>(j));
    return "";
  };
  Run run;
  if (std::string e = solve(&run); !e.empty()) return e;
  // Outlier views: far above the others (a mis-ordered or blurred detection), then one more solve.
  std::vector<double> rms;
  rms.reserve(index.size());
  for (const int i : index) rms.push_back(res.views[i].rms_px);
  std::vector<double> sorted = rms;
  std::sort(sorted.begin(), sorted.end());
  const double limit = std::max(3.0 * sorted[sorted.size() / 2], reject_rms_px);
  std::vector<int> kept;
  for (std::size_t j = 0; j < index.size(); ++j) {
    if (rms[j] > limit) {
      char b[96];
      std::snprintf(b, sizeof b, "reprojection RMS %.2f px > %.2f px", rms[j], limit);
      res.views[index[j]].used = false;
      res.views[index[j]].rejected_because = b;
    } else {
      kept.push_back(index[j]);
    }
  }
  if (kept.size() != index.size()) {
    index = kept;
    if (std::string e = solve(&run); !e.empty()) return e;
  }
  geometry::Intrinsics& k = res.intrinsics;
  k.width = size.width;
  k.height = size.height;
  k.fx = run.K.at<double>(0, 0);
  k.fy = run.K.at<double>(1, 1);
  k.ppx = run.K.at<double>(0, 2);
  k.ppy = run.K.at<double>(1, 2);
  k.model = geometry::DistortionModel::kBrownConrady;
  for (int i = 0; i < 5; ++i) k.coeffs[i] = run.dist.at<double>(i);
  res.rms_px = run.rms;
  res.std_fx = run.std_intr.at<double>(0);
  res.std_fy = run.std_intr.at<double>(1);
  res.std_ppx = run.std_intr.at<double>(2);
  res.std_ppy = run.std_intr.at<double>(3);
  for (int i = 0; i < 5; ++i) res.std_coeffs.push_back(run.std_intr.at<double>(4 + i));
  res.views_used = static_cast<int>(index.size());
  *out = res;
  return "";
}

std::string camera_info_yaml(const geometry::Intrinsics& k, const std::string& camera_name) {
  std::ostringstream s;
  s.precision(17);
  std::string quoted = "\"";
  for (const char c : camera_name) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  quoted += '"';
  s << "image_width: " << k.width << "\nimage_height: " << k.height << "\ncamera_name: " << quoted
    << "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [" << k.fx << ", 0, " << k.ppx << ", 0, " << k.fy << ", "
    << k.ppy << ", 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [";
  for (int i = 0; i < 5; ++i) s << (i ? ", " : "") << (k.model == geometry::DistortionModel::kNone ? 0.0 : k.coeffs[i]);
  s << "]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n"
    << "  rows: 3\n  cols: 4\n  data: [" << k.fx << ", 0, " << k.ppx << ", 0, 0, " << k.fy << ", " << k.ppy
    << ", 0, 0, 0, 1, 0]\n";
  return s.str();
}

std::string parse_camera_info(const std::string& text, const std::string& file, geometry::Intrinsics* out,
                              std::string* camera_name) {
  try {
    const YAML::Node n = YAML::Load(text);
    geometry::Intrinsics k;
    k.width = n["image_width"].as<int>();
    k.height = n["image_height"].as<int>();
    const YAML::Node K = n["camera_matrix"]["data"];
    if (!K || !K.IsSequence() || K.size() != 9) return file + ": camera_matrix.data must hold 9 numbers";
    k.fx = K[0].as<double>();
    k.ppx = K[2].as<double>();
    k.fy = K[4].as<double>();
    k.ppy = K[5].as<double>();
    if (K[1].as<double>() != 0.0 || K[3].as<double>() != 0.0 || K[6].as<double>() != 0.0 || K[7].as<double>() != 0.0 ||
        K[8].as<double>() != 1.0) {
      return file + ": camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)";
    }
    const std::string model = n["distortion_model"] ? n["distortion_model"].as<std::string>() : "plumb_bob";
    if (model != "plumb_bob") return file + ": distortion_model '" + model + "' (only plumb_bob maps to Brown-Conrady)";
    const YAML::Node D = n["distortion_coefficients"]["data"];
    if (!D || !D.IsSequence() || D.size() != 5) return file + ": distortion_coefficients.data must hold 5 numbers";
    bool any = false;
    for (int i = 0; i < 5; ++i) {
      k.coeffs[i] = D[i].as<double>();
      any |= k.coeffs[i] != 0.0;
    }
    k.model = any ? geometry::DistortionModel::kBrownConrady : geometry::DistortionModel::kNone;
    for (const double v : {k.fx, k.fy, k.ppx, k.ppy, k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3], k.coeffs[4]}) {
      if (!std::isfinite(v)) return file + ": camera_matrix and distortion_coefficients must be finite";
    }
    if (geometry::validate_intrinsics(k) != geometry::GeomStatus::kOk || k.ppx < 0 || k.ppx >= k.width || k.ppy < 0 ||
        k.ppy >= k.height) {
      return file + ": intrinsics rejected: image size and focal lengths must be positive, the principal point " +
             "inside the image (found " + std::to_string(k.width) + "x" + std::to_string(k.height) + ", fx " +
             std::to_string(k.fx) + ", principal point (" + std::to_string(k.ppx) + ", " + std::to_string(k.ppy) + "))";
    }
    *out = k;
    if (camera_name != nullptr) *camera_name = n["camera_name"] ? n["camera_name"].as<std::string>() : "";
    return "";
  } catch (const YAML::Exception& e) {
    return file + ": not a camera_info YAML: " + e.what();
  }
}

}  // namespace pointact::calibration
