// The one calibration file pointactd reads (YAML, one per camera): colour intrinsics (depth is aligned
// to colour), depth scale, the depth→colour extrinsic, and T_base_cam with how it was obtained.
// Loading validates every field; errors name the file, line, field, what was expected and what was found.
#pragma once

#include <optional>
#include <string>

#include "pointact/core/status.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::geometry {

inline constexpr int kCalibrationFormatVersion = 1;

struct ExtrinsicProvenance {
  std::string method = "unknown";  ///< e.g. "handeye_park", "manual", "synthetic_ground_truth"
  std::string date;                ///< ISO 8601, free text
  int samples = 0;                 ///< pose pairs used; 0 if not applicable
  std::optional<double> residual_rotation_deg;
  std::optional<double> residual_translation_mm;
};

struct Calibration {
  std::string camera_name;                    ///< free text, e.g. "d435_front" or a serial number
  Intrinsics color;                           ///< the intrinsics grounding pixels and aligned depth live in
  std::string intrinsics_source = "unknown";  ///< "factory", "pointact-calib", "camera_info", …
  double depth_scale_m = 0.001;               ///< metres per z16 unit
  Isometry3d T_color_depth = Isometry3d::Identity();
  Isometry3d T_base_cam = Isometry3d::Identity();  ///< camera = colour optical frame
  ExtrinsicProvenance base_extrinsic;
};

/// Parses calibration YAML text; `file` names it in messages. An error ("file:line: field 'a.b':
/// expected …, found …") leaves *out unspecified.
Status parse_calibration(const std::string& text, const std::string& file, Calibration* out);
Status load_calibration(const std::string& path, Calibration* out);

/// Writes every field with round-trip precision, so load(save(c)) == c exactly.
std::string calibration_to_yaml(const Calibration& calibration);
Status save_calibration(const std::string& path, const Calibration& calibration);

}  // namespace pointact::geometry
