// pointact-calib intrinsics (usage: cli_common.cpp).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "pointact/calibration/board.h"
#include "pointact/calibration/board_render.h"
#include "pointact/calibration/depth_check.h"
#include "pointact/calibration/handeye.h"
#include "pointact/calibration/intrinsics_calib.h"
#include "pointact/calibration/synthetic.h"
#include "pointact/core/cli.h"
#include "pointact/core/file_io.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/camera_model.h"
#include "pointact/geometry/lift.h"
#include "report.h"

namespace pointact::calibration {

namespace fs = std::filesystem;

int cmd_intrinsics(int argc, char** argv) {
  const Opts o =
      parse_opts(argc, argv, 2, {"--board", "--images", "--calib", "--camera-info", "--report", "--camera-name"});
  const BoardSpec board = board_opt(o);
  const std::string calib_path = need(o, "--calib"), dir = need(o, "--images");
  const std::vector<std::string> files = list_images(dir);
  if (files.empty()) return fail(dir + ": no .png or .jpg images");
  std::vector<cv::Mat> images;
  std::vector<BoardDetection> det;
  std::vector<std::string> names;
  cv::Size size;
  for (std::size_t i = 0; i < files.size(); ++i) {
    cv::Mat img = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    if (img.empty()) return fail(files[i] + ": not a readable image");
    if (size.area() == 0) size = img.size();
    if (img.size() != size) {
      return fail(files[i] + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", the others are " +
                  std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    det.push_back(detect_board(board, img));
    names.push_back(fs::path(files[i]).filename().string());
    std::fprintf(stderr, "\rdetecting: %zu/%zu", i + 1, files.size());
    images.push_back(img);
  }
  std::fprintf(stderr, "\n");
  IntrinsicsResult r;
  if (std::string e = calibrate_intrinsics(board, det, names, size, &r); !e.empty()) {
    for (const auto& v : r.views) {
      if (!v.used) std::fprintf(stderr, "  %s: %s\n", v.name.c_str(), v.rejected_because.c_str());
    }
    return fail(e);
  }
  for (const auto& v : r.views) {
    if (v.used) {
      std::printf("  %-28s %3d corners, RMS %.3f px\n", v.name.c_str(), v.corners, v.rms_px);
    } else {
      std::printf("  %-28s rejected: %s\n", v.name.c_str(), v.rejected_because.c_str());
    }
  }
  const auto& k = r.intrinsics;
  std::printf("RMS reprojection error %.4f px over %d of %zu views\n", r.rms_px, r.views_used, files.size());
  std::printf("fx %.3f ± %.3f, fy %.3f ± %.3f, ppx %.3f ± %.3f, ppy %.3f ± %.3f\n", k.fx, r.std_fx, k.fy, r.std_fy,
              k.ppx, r.std_ppx, k.ppy, r.std_ppy);
  std::printf("Brown-Conrady [k1 k2 p1 p2 k3] = [%.6f %.6f %.6f %.6f %.6f]\n", k.coeffs[0], k.coeffs[1], k.coeffs[2],
              k.coeffs[3], k.coeffs[4]);
  geometry::Calibration c;
  bool existed = false;
  if (std::string e = load_or_new(calib_path, &c, &existed); !e.empty()) return fail(e);
  c.color = k;
  char src[160];
  std::snprintf(src, sizeof src, "pointact-calib intrinsics %s: %d views, RMS %.3f px, board %s", today().c_str(),
                r.views_used, r.rms_px, board_to_string(board).c_str());
  c.intrinsics_source = src;
  if (o.count("--camera-name")) c.camera_name = o.at("--camera-name");
  if (const Status e = geometry::save_calibration(calib_path, c); !e.is_ok()) return fail(e.message());
  std::printf("%s %s\n", existed ? "updated" : "wrote", calib_path.c_str());
  if (o.count("--camera-info")) {
    if (const Status e = core::write_text_file(o.at("--camera-info"), camera_info_yaml(k, c.camera_name)); !e.is_ok()) {
      return fail(e.message());
    }
    std::printf("wrote %s\n", o.at("--camera-info").c_str());
  }
  const std::string report = o.count("--report") ? o.at("--report") : calib_path + ".intrinsics.png";
  std::vector<cv::Mat> reproj;
  cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.ppx, 0, k.fy, k.ppy, 0, 0, 1);
  cv::Mat D(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) D.at<double>(i) = k.coeffs[i];
  for (std::size_t i = 0; i < det.size() && i < 6; ++i) {
    cv::Mat rv, tv, pts;
    if (det[i].found && det[i].object_m.size() >= 4 && cv::solvePnP(det[i].object_m, det[i].image_px, K, D, rv, tv)) {
      std::vector<cv::Point2f> p;
      cv::projectPoints(det[i].object_m, rv, tv, K, D, p);
      pts = cv::Mat(p, true);
    }
    reproj.push_back(pts);
  }
  if (!write_intrinsics_report(report, images, det, r, reproj)) return fail("cannot write " + report);
  std::printf("wrote %s\n", report.c_str());
  return 0;
}

}  // namespace pointact::calibration
