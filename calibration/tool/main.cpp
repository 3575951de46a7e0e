// pointact-calib: camera intrinsics, hand-eye calibration and depth checks, writing the one calibration
// file pointactd reads (DESIGN.md §5); `lift` checks the whole chain at a pixel; `synth` writes datasets
// with known answers. Every calibrating command records how each part was obtained and writes a PNG report.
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

#include "capture.h"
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

namespace {

namespace fs = std::filesystem;
using namespace pointact;
using namespace pointact::calibration;

const char* kUsage =
    "Usage: pointact-calib COMMAND [options]\n"
    "\n"
    "  intrinsics --board SPEC --images DIR --calib FILE [--camera-info OUT.yaml] [--report PNG] [--camera-name N]\n"
    "      colour intrinsics (Brown-Conrady) from board images (*.png, *.jpg in DIR); writes or updates FILE\n"
    "  handeye --setup eye-to-hand|eye-in-hand --board SPEC --poses POSES.csv --calib FILE [--report PNG]\n"
    "          [--out RESULT.yaml]\n"
    "      eye-to-hand: T_base_cam into FILE; eye-in-hand: T_tcp_cam into RESULT.yaml (FILE is only read).\n"
    "      POSES.csv: image,x_m,y_m,z_m,qx,qy,qz,qw (TCP in the base frame; images relative to the CSV)\n"
    "  depthcheck --calib FILE --depth DEPTH.png [--color COLOR.png --board SPEC]\n"
    "      plane fit of aligned depth: fill rate, RMS, and bias / scale against the board seen in colour\n"
    "  lift --calib FILE --depth DEPTH.png --pixel U,V [--window N]\n"
    "      the base-frame point at pixel (U, V), or the status explaining why there is none\n"
    "  camera-info --calib FILE (--export OUT.yaml | --import IN.yaml)\n"
    "      ROS camera_info YAML out of / into the calibration file's colour intrinsics\n"
    "  capture --calib FILE --out DIR [--interval S | --key] [--count N] [--domain ID] [--profile P]\n"
    "          [--max-skew-ms MS]\n"
    "      synchronised colour, aligned depth and TCP pose samples over DDS (see capture --help)\n"
    "  synth intrinsics|eye-to-hand|eye-in-hand --board SPEC --out DIR [--count N] [--robot-noise MM,DEG]\n"
    "        [--seed S]\n"
    "      a rendered dataset with known answers (truth.yaml): board images, calibration.yaml and, for the\n"
    "      hand-eye kinds, poses.csv and aligned depth of the board (depth_NNN.png); D435-like 640x480\n"
    "\n"
    "SPEC: chessboard:SXxSY:SQUARE_M or charuco:SXxSY:SQUARE_M:MARKER_M[:DICT] (squares, metres), e.g.\n"
    "charuco:8x6:0.03:0.022:DICT_4X4_50. Board frame: origin top-left, +x along the first row, +y down,\n"
    "+z into the board (OpenCV >= 4.6). Exit: 0 ok, 1 failure, 2 usage.\n";

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr, "pointact-calib: %s (see --help)\n", msg.c_str());
  std::exit(2);
}

int fail(const std::string& msg) {
  std::fprintf(stderr, "pointact-calib: %s\n", msg.c_str());
  return 1;
}

using Opts = std::map<std::string, std::string>;

Opts parse_opts(int argc, char** argv, int first, const std::set<std::string>& allowed) {
  Opts o;
  for (int i = first; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (allowed.count(k) == 0) usage_error("unknown option '" + k + "' for " + argv[1]);
    if (i + 1 >= argc) usage_error(k + " needs a value");
    o[k] = argv[++i];
  }
  return o;
}

std::string need(const Opts& o, const char* k) {
  auto it = o.find(k);
  if (it == o.end()) usage_error(std::string(k) + " is required");
  return it->second;
}

BoardSpec board_opt(const Opts& o) {
  BoardSpec b;
  if (std::string e = parse_board(need(o, "--board"), &b); !e.empty()) usage_error(e);
  return b;
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

// Loads FILE when it exists (to update it), else starts a new calibration whose extrinsic says it is unset.
std::string load_or_new(const std::string& path, geometry::Calibration* c, bool* existed) {
  *existed = fs::exists(path);
  if (*existed) return geometry::load_calibration(path, c).message();
  *c = geometry::Calibration();
  c->camera_name = "camera";
  c->base_extrinsic.method = "none (run pointact-calib handeye)";
  return "";
}

std::vector<std::string> list_images(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg")) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

geometry::Intrinsics synth_camera() {
  // The D435 colour fixture with a little Brown-Conrady distortion, so that it is estimated too.
  return geometry::d435_color_640x480(geometry::DistortionModel::kBrownConrady, {0.08, -0.15, 0.0005, -0.0004, 0.05});
}

std::string transform_yaml(const char* key, const geometry::Isometry3d& T) {
  std::ostringstream s;
  s.precision(17);
  const Eigen::Quaterniond q(T.rotation());
  const Eigen::Vector3d t = T.translation();
  s << key << ":\n  translation_m: [" << t.x() << ", " << t.y() << ", " << t.z() << "]\n  rotation_xyzw: [" << q.x()
    << ", " << q.y() << ", " << q.z() << ", " << q.w() << "]\n";
  return s.str();
}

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
    if (v.used)
      std::printf("  %-28s %3d corners, RMS %.3f px\n", v.name.c_str(), v.corners, v.rms_px);
    else
      std::printf("  %-28s rejected: %s\n", v.name.c_str(), v.rejected_because.c_str());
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
    std::ofstream f(o.at("--camera-info"));
    f << camera_info_yaml(k, c.camera_name);
    if (!f) return fail("cannot write " + o.at("--camera-info"));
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

int cmd_handeye(int argc, char** argv) {
  const Opts o = parse_opts(argc, argv, 2, {"--setup", "--board", "--poses", "--calib", "--report", "--out"});
  const BoardSpec board = board_opt(o);
  const std::string setup_s = need(o, "--setup"), poses_path = need(o, "--poses"), calib_path = need(o, "--calib");
  if (setup_s != "eye-to-hand" && setup_s != "eye-in-hand") usage_error("--setup is eye-to-hand or eye-in-hand");
  const HandEyeSetup setup = setup_s == "eye-to-hand" ? HandEyeSetup::kEyeToHand : HandEyeSetup::kEyeInHand;
  if (setup == HandEyeSetup::kEyeInHand && !o.count("--out")) usage_error("eye-in-hand needs --out RESULT.yaml");
  if (setup == HandEyeSetup::kEyeToHand && o.count("--out"))
    usage_error("--out is for eye-in-hand (eye-to-hand updates --calib)");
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
    if (img.empty())
      return fail(poses_path + ": sample " + std::to_string(i + 1) + ": image " + img_path + " not readable");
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
    if (m.ok)
      std::printf("%-8s %.3f deg, %.2f mm from the refined result\n", m.name.c_str(), m.rot_diff_deg, m.trans_diff_mm);
    else
      std::printf("%-8s failed\n", m.name.c_str());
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
    std::ofstream f(o.at("--out"));
    f << "# pointact-calib handeye eye-in-hand, " << today() << ", " << robot.size() << " samples\n"
      << transform_yaml("T_tcp_cam", res.X) << transform_yaml("T_base_board", res.Y);
    if (!f) return fail("cannot write " + o.at("--out"));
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

int cmd_camera_info(int argc, char** argv) {
  const Opts o = parse_opts(argc, argv, 2, {"--calib", "--export", "--import"});
  const std::string path = need(o, "--calib");
  if (o.count("--export") == o.count("--import")) usage_error("give exactly one of --export and --import");
  geometry::Calibration c;
  if (o.count("--export")) {
    if (const Status e = geometry::load_calibration(path, &c); !e.is_ok()) return fail(e.message());
    if (c.color.model != geometry::DistortionModel::kBrownConrady &&
        c.color.model != geometry::DistortionModel::kNone) {
      return fail(path + ": colour model " + geometry::model_name(c.color.model) + " has no plumb_bob equivalent");
    }
    std::ofstream f(o.at("--export"));
    f << camera_info_yaml(c.color, c.camera_name);
    if (!f) return fail("cannot write " + o.at("--export"));
    std::printf("wrote %s\n", o.at("--export").c_str());
    return 0;
  }
  std::string info_text;
  if (const Status st = core::read_file(o.at("--import"), &info_text); !st.is_ok()) return fail(st.message());
  geometry::Intrinsics k;
  std::string name;
  if (std::string e = parse_camera_info(info_text, o.at("--import"), &k, &name); !e.empty()) return fail(e);
  bool existed = false;
  if (std::string e = load_or_new(path, &c, &existed); !e.empty()) return fail(e);
  c.color = k;
  c.intrinsics_source = "camera_info " + o.at("--import") + " (imported " + today() + ")";
  if (!name.empty()) c.camera_name = name;
  if (const Status e = geometry::save_calibration(path, c); !e.is_ok()) return fail(e.message());
  std::printf("%s %s\n", existed ? "updated" : "wrote", path.c_str());
  return 0;
}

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
  if (const Status e = geometry::save_calibration((out / "calibration.yaml").string(), c); !e.is_ok()) return fail(e.message());
  std::printf("wrote %zu images, %s, truth.yaml and calibration.yaml (true intrinsics) to %s\n", poses.size(),
              robot.empty() ? "no poses" : "poses.csv", out.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  try {
    if (cmd == "intrinsics") return cmd_intrinsics(argc, argv);
    if (cmd == "handeye") return cmd_handeye(argc, argv);
    if (cmd == "depthcheck") return cmd_depthcheck(argc, argv);
    if (cmd == "lift") return cmd_lift(argc, argv);
    if (cmd == "camera-info") return cmd_camera_info(argc, argv);
    if (cmd == "synth") return cmd_synth(argc, argv);
    if (cmd == "capture") return cmd_capture(argc, argv);
  } catch (const cv::Exception& e) {
    return fail(std::string("OpenCV: ") + e.what());
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  usage_error("unknown command '" + cmd + "'");
}
