// pointact-calib synth (usage: cli_common.cpp).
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

int cmd_synth(int argc, char** argv) {
  if (argc < 3) usage_error("synth needs intrinsics, eye-to-hand or eye-in-hand");
  const std::string kind = argv[2];
  if (kind != "intrinsics" && kind != "eye-to-hand" && kind != "eye-in-hand")
    usage_error("unknown synth kind '" + kind + "'");
  const Opts o = parse_opts(argc, argv, 3, {"--board", "--out", "--count", "--robot-noise", "--seed"});
  const BoardSpec board = board_opt(o);
  const fs::path out = need(o, "--out");
  const int count = o.count("--count")
                        ? static_cast<int>(core::int_arg("pointact-calib synth", "--count", o.at("--count"), 1, 1000))
                        : 15;
  const unsigned seed =
      o.count("--seed")
          ? static_cast<unsigned>(core::int_arg("pointact-calib synth", "--seed", o.at("--seed"), 0, 4294967295LL))
          : 1u;
  double noise_mm = 0, noise_deg = 0;
  if (o.count("--robot-noise")) {
    char comma = 0;
    std::stringstream ns(o.at("--robot-noise"));
    if (!(ns >> noise_mm >> comma >> noise_deg) || comma != ',') usage_error("--robot-noise takes MM,DEG");
  }
  if (count < 1 || count > 500) usage_error("--count is 1..500");
  fs::create_directories(out);
  const geometry::Intrinsics k = synth_camera();
  const RayTable rays = make_ray_table(k, 3);
  const BoardRenderer br = make_board_renderer(board);
  geometry::Calibration c;
  c.camera_name = "synthetic_d435";
  c.color = k;
  c.intrinsics_source = "synthetic ground truth";
  std::ostringstream truth;
  truth.precision(17);
  truth << "board: " << board_to_string(board) << "\nfx: " << k.fx << "\nfy: " << k.fy << "\nppx: " << k.ppx
        << "\nppy: " << k.ppy << "\n";
  std::vector<geometry::Isometry3d> poses;
  std::vector<PoseSample> robot;
  if (kind == "intrinsics") {
    poses = intrinsics_view_poses(board, k, count, seed);
  } else {
    const HandEyeTruth t =
        make_handeye_dataset(kind == "eye-to-hand" ? HandEyeSetup::kEyeToHand : HandEyeSetup::kEyeInHand, board, count,
                             noise_mm, noise_deg, seed);
    poses = t.T_cam_board;
    robot = t.robot;
    truth << transform_yaml(kind == "eye-to-hand" ? "T_base_cam" : "T_tcp_cam", t.X);
    if (kind == "eye-to-hand") c.T_base_cam = geometry::Isometry3d::Identity();  // to be calibrated
    c.base_extrinsic.method = "none (synthetic dataset: run handeye)";
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::fprintf(stderr, "\rrendering: %zu/%zu", i + 1, poses.size());
    char name[32];
    std::snprintf(name, sizeof name, kind == "intrinsics" ? "view_%03zu.png" : "pose_%03zu.png", i);
    if (!cv::imwrite((out / name).string(), render_board(br, rays, poses[i], 0.0, seed + static_cast<unsigned>(i)))) {
      return fail("cannot write " + (out / name).string());
    }
    if (kind == "intrinsics") continue;
    // Aligned depth of the board (0 = no return off the board), for depthcheck and lift.
    const cv::Mat depth = render_board_depth(board, k, poses[i], c.depth_scale_m);
    std::snprintf(name, sizeof name, "depth_%03zu.png", i);
    if (!cv::imwrite((out / name).string(), depth)) return fail("cannot write " + (out / name).string());
  }
  std::fprintf(stderr, "\n");
  if (!robot.empty()) {
    std::ofstream f(out / "poses.csv");
    f << pose_csv(robot);
    if (!f) return fail("cannot write " + (out / "poses.csv").string());
  }
  std::ofstream tf(out / "truth.yaml");
  tf << truth.str();
  if (!tf) return fail("cannot write " + (out / "truth.yaml").string());
  if (const Status e = geometry::save_calibration((out / "calibration.yaml").string(), c); !e.is_ok())
    return fail(e.message());
  std::printf("wrote %zu images, %s, truth.yaml and calibration.yaml (true intrinsics) to %s\n", poses.size(),
              robot.empty() ? "no poses" : "poses.csv", out.string().c_str());
  return 0;
}

}  // namespace pointact::calibration
