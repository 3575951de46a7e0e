// pointact-calib handeye (usage: cli_common.cpp).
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

int cmd_handeye(int argc, char** argv) {
  const Opts o = parse_opts(argc, argv, 2, {"--setup", "--board", "--poses", "--calib", "--report", "--out"});
  const BoardSpec board = board_opt(o);
  const std::string setup_s = need(o, "--setup"), poses_path = need(o, "--poses"), calib_path = need(o, "--calib");
  if (setup_s != "eye-to-hand" && setup_s != "eye-in-hand") usage_error("--setup is eye-to-hand or eye-in-hand");
  const HandEyeSetup setup = setup_s == "eye-to-hand" ? HandEyeSetup::kEyeToHand : HandEyeSetup::kEyeInHand;
  if (setup == HandEyeSetup::kEyeInHand && !o.count("--out")) usage_error("eye-in-hand needs --out RESULT.yaml");
  if (setup == HandEyeSetup::kEyeToHand && o.count("--out")) {
    usage_error("--out is for eye-in-hand (eye-to-hand updates --calib)");
  }
  if (board.kind == BoardSpec::Kind::kChessboard) {
    // A chessboard's corner order flips under a half turn (and a square grid under a quarter turn), which
    // would silently corrupt the board poses: hand-eye needs the unambiguous ChArUco ids.
    usage_error("hand-eye needs a ChArUco board (a chessboard's orientation is ambiguous)");
  }
  geometry::Calibration c;
  if (const Status e = geometry::load_calibration(calib_path, &c); !e.is_ok()) return fail(e.message());
  std::string poses_text;
  if (const Status st = core::read_file(poses_path, &poses_text); !st.is_ok()) return fail(st.message());
  std::vector<PoseSample> robot;
  if (std::string e = parse_pose_csv(poses_text, poses_path, &robot); !e.empty()) return fail(e);
  const fs::path base = fs::path(poses_path).parent_path();
  std::vector<geometry::Isometry3d> boards;
  std::vector<double> rms;
  for (std::size_t i = 0; i < robot.size(); ++i) {
    const std::string img_path = (base / robot[i].image).string();
    const cv::Mat img = cv::imread(img_path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      return fail(poses_path + ": sample " + std::to_string(i + 1) + ": image " + img_path + " not readable");
    }
    if (img.cols != c.color.width || img.rows != c.color.height) {
      return fail(img_path + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                  ", the calibration's colour is " + std::to_string(c.color.width) + "x" +
                  std::to_string(c.color.height));
    }
    const BoardDetection d = detect_board(board, img);
    if (!d.found) return fail(img_path + ": no board (" + d.problem + "); remove the sample or retake it");
    geometry::Isometry3d T;
    double r = 0;
    if (!estimate_board_pose(d, c.color, &T, &r)) return fail(img_path + ": the board pose is not determined");
    boards.push_back(T);
    rms.push_back(r);
    std::fprintf(stderr, "\rboard poses: %zu/%zu", i + 1, robot.size());
  }
  std::fprintf(stderr, "\n");
  HandEyeResult res;
  if (std::string e = solve_handeye(setup, robot, boards, rms, HandEyeOptions(), &res); !e.empty()) return fail(e);
  for (const auto& m : res.methods) {
    if (m.ok) {
      std::printf("%-8s %.3f deg, %.2f mm from the refined result\n", m.name.c_str(), m.rot_diff_deg, m.trans_diff_mm);
    } else {
      std::printf("%-8s failed\n", m.name.c_str());
    }
  }
  std::printf("AX = XB residual RMS over all %d pairs of the samples used: %.3f deg, %.2f mm\n", res.pairs_used,
              res.axxb_rot_rms_deg, res.axxb_trans_rms_mm);
  for (const auto& d : res.dropped_samples) {
    std::printf("  %-24s dropped: within 5 deg (or beyond 175 deg) of another sample's rotation\n", d.c_str());
  }
  for (const auto& s : res.samples) {
    std::printf("  %-24s board scatter %.2f mm, %.3f deg, reprojection %.3f px%s\n", s.image.c_str(), s.scatter_mm,
                s.scatter_deg, s.reprojection_rms_px, s.suspect ? "  SUSPECT (excluded)" : "");
  }
  const auto t = res.X.translation();
  const Eigen::Quaterniond q(res.X.rotation());
  std::printf("%s = t (%.4f, %.4f, %.4f) m, q xyzw (%.5f, %.5f, %.5f, %.5f)\n",
              setup == HandEyeSetup::kEyeToHand ? "T_base_cam" : "T_tcp_cam", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
              q.w());
  if (setup == HandEyeSetup::kEyeToHand) {
    c.T_base_cam = res.X;
    c.base_extrinsic.method = "handeye_eye_to_hand_park_refined";
    c.base_extrinsic.date = today();
    c.base_extrinsic.samples = static_cast<int>(robot.size() - res.suspects.size());
    c.base_extrinsic.residual_rotation_deg = res.axxb_rot_rms_deg;
    c.base_extrinsic.residual_translation_mm = res.axxb_trans_rms_mm;
    if (const Status e = geometry::save_calibration(calib_path, c); !e.is_ok()) return fail(e.message());
    std::printf("updated %s (T_base_cam)\n", calib_path.c_str());
  } else {
    const std::string text = "# pointact-calib handeye eye-in-hand, " + today() + ", " + std::to_string(robot.size()) +
                             " samples\n" + transform_yaml("T_tcp_cam", res.X) + transform_yaml("T_base_board", res.Y);
    if (const Status e = core::write_text_file(o.at("--out"), text); !e.is_ok()) return fail(e.message());
    std::printf("wrote %s\n", o.at("--out").c_str());
  }
  const std::string report = o.count("--report") ? o.at("--report") : calib_path + ".handeye.png";
  if (!write_handeye_report(report, res)) return fail("cannot write " + report);
  std::printf("wrote %s\n", report.c_str());
  if (!res.suspects.empty()) {
    std::printf("WARNING: %zu suspect sample(s) were excluded; check them (a stale robot pose, a moved board?)\n",
                res.suspects.size());
  }
  for (const auto& m : res.methods) {
    if (m.ok && (m.trans_diff_mm > 5.0 || m.rot_diff_deg > 0.5)) {
      std::printf("WARNING: %s differs by %.2f mm / %.2f deg from the refined result: the data may be degenerate\n",
                  m.name.c_str(), m.trans_diff_mm, m.rot_diff_deg);
    }
  }
  return 0;
}

}  // namespace pointact::calibration
