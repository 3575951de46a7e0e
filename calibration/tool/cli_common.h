// What every pointact-calib command shares: the usage text, strict option parsing (unknown options and
// missing values are usage errors, exit 2), failure reporting (exit 1) and small file helpers.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::calibration {

extern const char* const kUsage;

[[noreturn]] void usage_error(const std::string& msg);
/// Prints "pointact-calib: msg" and returns 1 (the failure exit status).
int fail(const std::string& msg);

using Opts = std::map<std::string, std::string>;
/// argv[first…] as --key value pairs, each key one of `allowed`; --help prints the usage and exits 0.
Opts parse_opts(int argc, char** argv, int first, const std::set<std::string>& allowed);
/// The value of a required option.
std::string need(const Opts& o, const char* k);
/// The --board SPEC option, parsed.
BoardSpec board_opt(const Opts& o);
/// Now, ISO 8601 UTC (provenance dates).
std::string today();
/// Loads FILE when it exists (to update it), else starts a new calibration whose extrinsic says it is
/// unset. "" on success.
std::string load_or_new(const std::string& path, geometry::Calibration* c, bool* existed);
/// *.png, *.jpg, *.jpeg in `dir`, sorted.
std::vector<std::string> list_images(const std::string& dir);
/// The camera `synth` renders with: the D435 colour fixture with a little Brown-Conrady distortion.
geometry::Intrinsics synth_camera();
/// "key:\n  translation_m: [...]\n  rotation_xyzw: [...]\n" at full precision.
std::string transform_yaml(const char* key, const geometry::Isometry3d& T);

}  // namespace pointact::calibration
