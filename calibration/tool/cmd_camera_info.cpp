// pointact-calib camera-info (usage: cli_common.cpp).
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
    if (const Status e = core::write_text_file(o.at("--export"), camera_info_yaml(c.color, c.camera_name));
        !e.is_ok()) {
      return fail(e.message());
    }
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

}  // namespace pointact::calibration
