#include "cli_common.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "pointact/geometry/camera_fixtures.h"

namespace pointact::calibration {

namespace fs = std::filesystem;

const char* const kUsage =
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
    "          [--max-skew-ms MS] [--security DIR]\n"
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

}  // namespace pointact::calibration
