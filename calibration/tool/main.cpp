// pointact-calib: camera intrinsics, hand-eye calibration and depth checks, writing the one calibration
// file pointactd reads (DESIGN.md §5); `lift` checks the whole chain at a pixel; `synth` writes datasets
// with known answers. Every calibrating command records how each part was obtained and writes a PNG report.
// One file per command (cmd_*.cpp, capture.cpp); the shared option handling is cli_common.cpp.
#include <cstdio>
#include <exception>
#include <opencv2/core.hpp>
#include <string>

#include "cli_common.h"
#include "commands.h"

int main(int argc, char** argv) {
  using namespace pointact::calibration;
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
