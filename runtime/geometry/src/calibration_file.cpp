#include "pointact/geometry/calibration_file.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "pointact/config/yaml_reader.h"
#include "pointact/core/durable_file.h"
#include "pointact/core/file_io.h"

namespace pointact::geometry {
namespace {

using config::format_double;
using config::MapReader;

constexpr double kRotationTolerance = 1e-4;

std::vector<std::string> model_names() {
  return {"none", "brown_conrady", "inverse_brown_conrady", "modified_brown_conrady", "ftheta", "kannala_brandt4"};
}

Isometry3d read_transform(MapReader& r, const std::string& key_prefix_note) {
  const std::vector<double> rot = r.matrix("rotation", 3, 3);
  const std::vector<double> t = r.numbers("translation_m", 3);
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R(i, j) = rot[3 * i + j];
  }
  if (!is_rotation(R, kRotationTolerance)) {
    const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    r.fail("rotation", "expected a rotation matrix (orthonormal, det +1, within " + format_double(kRotationTolerance) +
                           ")" + key_prefix_note + ", found max |RᵀR − I| = " + format_double(orth) +
                           " and det = " + format_double(R.determinant()));
  }
  return make_transform(R, Eigen::Vector3d(t[0], t[1], t[2]));
}

Intrinsics read_intrinsics(MapReader& r) {
  Intrinsics k;
  k.width = r.integer("width", 1, 65535);
  k.height = r.integer("height", 1, 65535);
  k.fx = r.positive("fx");
  k.fy = r.positive("fy");
  k.ppx = r.number("ppx");
  k.ppy = r.number("ppy");
  k.model = *model_from_name(r.choice("model", model_names()));
  const std::vector<double> c = r.numbers("coeffs", 5);
  for (int i = 0; i < 5; ++i) k.coeffs[i] = c[i];
  if (k.model == DistortionModel::kModifiedBrownConrady) {
    r.fail("model",
           "modified_brown_conrady can only project, not deproject, so no pixel could be lifted; "
           "use the camera's inverse_brown_conrady or brown_conrady intrinsics");
  }
  if (k.model == DistortionModel::kFTheta && !(k.coeffs[0] > 0)) {
    r.fail("coeffs", "expected a positive field-of-view parameter coeffs[0] for model ftheta, found " +
                         format_double(k.coeffs[0]));
  }
  return k;
}

void write_matrix(std::ostringstream& out, const char* indent, const Eigen::Matrix3d& R) {
  out << indent << "rotation:  # row-major\n";
  for (int i = 0; i < 3; ++i) {
    out << indent << "  - [" << format_double(R(i, 0)) << ", " << format_double(R(i, 1)) << ", "
        << format_double(R(i, 2)) << "]\n";
  }
}

void write_vector(std::ostringstream& out, const char* indent, const char* key, const Eigen::Vector3d& t) {
  out << indent << key << ": [" << format_double(t.x()) << ", " << format_double(t.y()) << ", " << format_double(t.z())
      << "]\n";
}

// Strings are written double-quoted so YAML never reinterprets them (e.g. "yes", "1.0", dates).
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    q += c;
  }
  return q + "\"";
}

}  // namespace

Status parse_calibration(const std::string& text, const std::string& file, Calibration* out) {
  try {
    const YAML::Node doc = config::parse_yaml(text, file);
    if (!doc || doc.IsNull()) return Status::error(StatusCode::kFormat, "%s: empty calibration file", file.c_str());
    MapReader root(doc, "", file);
    const int version = root.integer("format_version", 1, 1000);
    if (version != kCalibrationFormatVersion) {
      root.fail("format_version", "expected " + std::to_string(kCalibrationFormatVersion) + ", found " +
                                      std::to_string(version) + " (written by a newer pointact?)");
    }
    Calibration c;
    c.camera_name = root.string("camera_name");
    {
      MapReader color = root.map("color");
      c.color = read_intrinsics(color);
      c.intrinsics_source = color.string("source");
      color.finish();
    }
    {
      MapReader depth = root.map("depth");
      c.depth_scale_m = depth.positive("scale_m");
      if (c.depth_scale_m > 0.1) {
        depth.fail("scale_m",
                   "expected metres per z16 unit (0.001 for a D435), found " + format_double(c.depth_scale_m));
      }
      MapReader ext = depth.map("T_color_depth");
      c.T_color_depth = read_transform(ext, "");
      ext.finish();
      depth.finish();
    }
    {
      MapReader base = root.map("T_base_cam");
      c.T_base_cam = read_transform(base, "");
      c.base_extrinsic.method = base.string("method");
      c.base_extrinsic.date = base.has("date") ? base.string("date") : "";
      c.base_extrinsic.samples = base.has("samples") ? base.integer("samples", 0, 1000000) : 0;
      if (base.has("residual_rotation_deg"))
        c.base_extrinsic.residual_rotation_deg = base.non_negative("residual_rotation_deg");
      if (base.has("residual_translation_mm")) {
        c.base_extrinsic.residual_translation_mm = base.non_negative("residual_translation_mm");
      }
      base.finish();
    }
    root.finish();
    *out = std::move(c);
    return Status::ok();
  } catch (const config::YamlError& e) {
    return Status::error(StatusCode::kFormat, "%s", e.what());
  } catch (const YAML::Exception& e) {
    return Status::error(StatusCode::kFormat, "%s: %s", file.c_str(), e.what());
  }
}

Status load_calibration(const std::string& path, Calibration* out) {
  std::string text;
  POINTACT_RETURN_IF_ERROR(core::read_file(path, &text));
  return parse_calibration(text, path, out);
}

std::string calibration_to_yaml(const Calibration& c) {
  std::ostringstream out;
  out << "# pointact calibration file. Frames: T_A_B maps points in frame B to frame A; the camera frame is\n"
         "# the colour optical frame (X right, Y down, Z forward), depth is aligned to colour. Units: metres.\n";
  out << "format_version: " << kCalibrationFormatVersion << "\n";
  out << "camera_name: " << quoted(c.camera_name) << "\n";
  out << "color:\n";
  out << "  width: " << c.color.width << "\n  height: " << c.color.height << "\n";
  out << "  fx: " << format_double(c.color.fx) << "\n  fy: " << format_double(c.color.fy) << "\n";
  out << "  ppx: " << format_double(c.color.ppx) << "\n  ppy: " << format_double(c.color.ppy) << "\n";
  out << "  model: " << model_name(c.color.model) << "\n";
  out << "  coeffs: [";
  for (int i = 0; i < 5; ++i) out << (i ? ", " : "") << format_double(c.color.coeffs[i]);
  out << "]\n";
  out << "  source: " << quoted(c.intrinsics_source) << "\n";
  out << "depth:\n";
  out << "  scale_m: " << format_double(c.depth_scale_m) << "\n";
  out << "  T_color_depth:\n";
  write_matrix(out, "    ", c.T_color_depth.linear());
  write_vector(out, "    ", "translation_m", c.T_color_depth.translation());
  out << "T_base_cam:\n";
  write_matrix(out, "  ", c.T_base_cam.linear());
  write_vector(out, "  ", "translation_m", c.T_base_cam.translation());
  out << "  method: " << quoted(c.base_extrinsic.method) << "\n";
  out << "  date: " << quoted(c.base_extrinsic.date) << "\n";
  out << "  samples: " << c.base_extrinsic.samples << "\n";
  if (c.base_extrinsic.residual_rotation_deg) {
    out << "  residual_rotation_deg: " << format_double(*c.base_extrinsic.residual_rotation_deg) << "\n";
  }
  if (c.base_extrinsic.residual_translation_mm) {
    out << "  residual_translation_mm: " << format_double(*c.base_extrinsic.residual_translation_mm) << "\n";
  }
  return out.str();
}

Status save_calibration(const std::string& path, const Calibration& calibration) {
  // A crash or power cut mid-save leaves the old calibration, never half of the new one.
  return core::write_file_durably(path, calibration_to_yaml(calibration));
}

}  // namespace pointact::geometry
