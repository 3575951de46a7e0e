// pointact-calib depthcheck (usage: cli_common.cpp).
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

int cmd_depthcheck(int argc, char** argv) {
  const Opts o = parse_opts(argc, argv, 2, {"--calib", "--depth", "--color", "--board"});
  geometry::Calibration c;
  if (const Status e = geometry::load_calibration(need(o, "--calib"), &c); !e.is_ok()) return fail(e.message());
  const cv::Mat depth = cv::imread(need(o, "--depth"), cv::IMREAD_UNCHANGED);
  if (depth.empty()) return fail(o.at("--depth") + ": not a readable image");
  BoardSpec board;
  geometry::Isometry3d T;
  bool have = false;
  if (o.count("--color")) {
    board = board_opt(o);
    const cv::Mat color = cv::imread(o.at("--color"), cv::IMREAD_GRAYSCALE);
    if (color.empty()) return fail(o.at("--color") + ": not a readable image");
    const BoardDetection d = detect_board(board, color);
    if (!d.found) return fail(o.at("--color") + ": no board (" + d.problem + ")");
    if (!estimate_board_pose(d, c.color, &T, nullptr)) return fail(o.at("--color") + ": board pose not determined");
    have = true;
  }
  DepthCheckResult r;
  if (std::string e = depth_check(c, depth, have ? &board : nullptr, have ? &T : nullptr, &r); !e.empty())
    return fail(e);
  std::printf("region %d px, fill rate %.1f %%, plane at %.4f m, depth RMS about the plane %.2f mm\n", r.roi_pixels,
              100 * r.fill_rate, r.plane_distance_m, r.plane_rms_mm);
  if (r.have_board) {
    std::printf(
        "against the board seen in colour: bias %+.2f mm (+ = depth behind the board), RMS %.2f mm, "
        "depth / board-plane depth %.4f\n",
        r.bias_mm, r.rms_to_board_mm, r.scale_ratio);
    if (std::abs(r.scale_ratio - 1) > 0.01)
      std::printf("WARNING: depth scale looks off by %.1f %%\n", 100 * (r.scale_ratio - 1));
    if (std::abs(r.bias_mm) > 5)
      std::printf("WARNING: depth is biased by %.1f mm against colour (alignment?)\n", r.bias_mm);
  }
  if (r.fill_rate < 0.8) std::printf("WARNING: fill rate below 80 %%: holes where the grounding may land\n");
  return 0;
}

}  // namespace pointact::calibration
