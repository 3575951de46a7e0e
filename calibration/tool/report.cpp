#include "report.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace pointact::calibration {
namespace {

const auto kFont = cv::FONT_HERSHEY_SIMPLEX;

void text(cv::Mat& img, const std::string& s, int x, int y, double scale = 0.45, cv::Scalar c = {0, 0, 0}) {
  cv::putText(img, s, {x, y}, kFont, scale, std::move(c), 1, cv::LINE_AA);
}

cv::Mat bgr(const cv::Mat& m) {
  if (m.channels() == 3) return m.clone();
  cv::Mat out;
  cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  return out;
}

}  // namespace

bool write_intrinsics_report(const std::string& path, const std::vector<cv::Mat>& images,
                             const std::vector<BoardDetection>& detections, const IntrinsicsResult& result,
                             const std::vector<cv::Mat>& reprojected) {
  const int tile_w = 320, tile_h = 240, cols = 3;
  const int shown = std::min<int>(6, static_cast<int>(images.size()));
  const int rows = (shown + cols - 1) / cols;
  const int bars_h = 200;
  cv::Mat sheet(rows * tile_h + bars_h + 60, cols * tile_w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < shown; ++i) {
    cv::Mat img = bgr(images[i]);
    const auto& d = detections[i];
    for (std::size_t c = 0; c < d.image_px.size(); ++c) {
      cv::circle(img, d.image_px[c], 3, {0, 200, 0}, 1, cv::LINE_AA);
      if (i < static_cast<int>(reprojected.size()) && !reprojected[i].empty()) {
        const cv::Point2f r = reprojected[i].at<cv::Point2f>(static_cast<int>(c));
        cv::line(img, d.image_px[c], d.image_px[c] + 20 * (r - d.image_px[c]), {0, 0, 255}, 1, cv::LINE_AA);
      }
    }
    cv::Mat tile;
    cv::resize(img, tile, {tile_w, tile_h});
    text(tile, result.views[i].name + (result.views[i].used ? "" : " (rejected)"), 4, 14, 0.4, {0, 0, 255});
    tile.copyTo(sheet(cv::Rect((i % cols) * tile_w, (i / cols) * tile_h, tile_w, tile_h)));
  }
  const int y0 = rows * tile_h + 20;
  char b[256];
  std::snprintf(b, sizeof b, "RMS %.3f px over %d views; fx %.2f fy %.2f ppx %.2f ppy %.2f (residuals x20 in red)",
                result.rms_px, result.views_used, result.intrinsics.fx, result.intrinsics.fy, result.intrinsics.ppx,
                result.intrinsics.ppy);
  text(sheet, b, 6, y0);
  double mx = 0.1;
  for (const auto& v : result.views) mx = std::max(mx, v.rms_px);
  const int n = static_cast<int>(result.views.size());
  const int bw = std::max(2, (sheet.cols - 40) / std::max(1, n));
  for (int i = 0; i < n; ++i) {
    const auto& v = result.views[i];
    const int h = static_cast<int>((bars_h - 20) * v.rms_px / mx);
    const cv::Scalar c = v.used ? cv::Scalar(180, 120, 40) : cv::Scalar(0, 0, 220);
    cv::rectangle(sheet, {20 + i * bw, y0 + bars_h - h}, {20 + (i + 1) * bw - 2, y0 + bars_h}, c, cv::FILLED);
  }
  std::snprintf(b, sizeof b, "per-view RMS (max %.2f px; red = rejected)", mx);
  text(sheet, b, 6, y0 + bars_h + 25);
  return cv::imwrite(path, sheet);
}

bool write_handeye_report(const std::string& path, const HandEyeResult& r) {
  const int W = 900, H = 420;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  char b[256];
  std::snprintf(b, sizeof b, "hand-eye (%s): %d pairs used, %d dropped; AX=XB RMS %.3f deg / %.2f mm",
                r.setup == HandEyeSetup::kEyeToHand ? "eye-to-hand" : "eye-in-hand", r.pairs_used, r.pairs_dropped,
                r.axxb_rot_rms_deg, r.axxb_trans_rms_mm);
  text(img, b, 10, 20);
  int y = 42;
  for (const auto& m : r.methods) {
    if (m.ok) {
      std::snprintf(b, sizeof b, "%-8s vs refined: %.3f deg, %.2f mm", m.name.c_str(), m.rot_diff_deg, m.trans_diff_mm);
    } else {
      std::snprintf(b, sizeof b, "%-8s failed", m.name.c_str());
    }
    text(img, b, 10, y);
    y += 18;
  }
  double mx = 1.0;
  for (const auto& s : r.samples) mx = std::max(mx, s.scatter_mm);
  const int n = static_cast<int>(r.samples.size()), x0 = 40, y_base = H - 40, hmax = H - 160;
  const int bw = std::max(4, (W - 60) / std::max(1, n));
  for (int i = 0; i < n; ++i) {
    const auto& s = r.samples[i];
    const int h = static_cast<int>(hmax * s.scatter_mm / mx);
    cv::rectangle(img, {x0 + i * bw, y_base - h}, {x0 + (i + 1) * bw - 3, y_base},
                  s.suspect ? cv::Scalar(0, 0, 220) : cv::Scalar(180, 120, 40), cv::FILLED);
  }
  std::snprintf(b, sizeof b, "per-sample board scatter around the estimate, mm (max %.2f; red = suspect, excluded)",
                mx);
  text(img, b, 10, H - 15);
  return cv::imwrite(path, img);
}

}  // namespace pointact::calibration
