// pointact-calib lift (usage: cli_common.cpp).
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

int cmd_lift(int argc, char** argv) {
  const Opts o = parse_opts(argc, argv, 2, {"--calib", "--depth", "--pixel", "--window"});
  geometry::Calibration c;
  if (const Status e = geometry::load_calibration(need(o, "--calib"), &c); !e.is_ok()) return fail(e.message());
  const cv::Mat depth = cv::imread(need(o, "--depth"), cv::IMREAD_UNCHANGED);
  if (depth.empty() || depth.type() != CV_16UC1) return fail(o.at("--depth") + ": not a 16-bit depth PNG");
  if (depth.cols != c.color.width || depth.rows != c.color.height)
    return fail(o.at("--depth") + ": size differs from the calibration's colour stream");
  double u = 0, v = 0;
  char comma = 0;
  std::stringstream ps(need(o, "--pixel"));
  if (!(ps >> u >> comma >> v) || comma != ',' || !ps.eof() || !std::isfinite(u) || !std::isfinite(v)) {
    usage_error("--pixel takes U,V (pixels), not '" + o.at("--pixel") + "'");
  }
  geometry::RobustDepthParams p;
  if (o.count("--window")) {
    p.window_px = static_cast<int>(core::int_arg("pointact-calib lift", "--window", o.at("--window"), 1, 99));
    if (p.window_px < 1 || p.window_px > geometry::kMaxWindowPx || p.window_px % 2 == 0) {
      usage_error("--window is odd, 1.." + std::to_string(geometry::kMaxWindowPx));
    }
  }
  const geometry::DepthImageView view{depth.ptr<std::uint16_t>(), depth.cols, depth.rows, depth.cols, c.depth_scale_m};
  geometry::LiftResult r;
  const geometry::GeomStatus st = geometry::lift(Eigen::Vector2d(u, v), view, c.color, c.T_base_cam, p, &r);
  if (st != geometry::GeomStatus::kOk) {
    std::printf("no point at (%.1f, %.1f): %s (window %d px: %d valid of %d)\n", u, v, geometry::to_string(st),
                p.window_px, r.depth.valid_count, r.depth.window_count);
    return 1;
  }
  std::printf("p_base_m = (%.4f, %.4f, %.4f)  [camera frame (%.4f, %.4f, %.4f) m, depth %.4f m from %d of %d pixels]\n",
              r.p_base_m.x(), r.p_base_m.y(), r.p_base_m.z(), r.p_cam_m.x(), r.p_cam_m.y(), r.p_cam_m.z(),
              r.depth.depth_m, r.depth.inlier_count, r.depth.window_count);
  return 0;
}

}  // namespace pointact::calibration
