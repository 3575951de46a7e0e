#include "pointact/geometry/calibration_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace pointact::geometry {
namespace {

const char* kGood = R"(format_version: 1
camera_name: "d435_front"
color:
  width: 640
  height: 480
  fx: 612.405
  fy: 610.649
  ppx: 314.251
  ppy: 237.778
  model: inverse_brown_conrady
  coeffs: [0, 0, 0, 0, 0]
  source: "factory"
depth:
  scale_m: 0.001
  T_color_depth:
    rotation:
      - [1, 0, 0]
      - [0, 1, 0]
      - [0, 0, 1]
    translation_m: [0.0146, -0.00012, 0.00048]
T_base_cam:
  rotation:
    - [0, -0.70710678118654757, 0.70710678118654757]
    - [-1, 0, 0]
    - [0, -0.70710678118654757, -0.70710678118654757]
  translation_m: [0.9, 0.05, 0.62]
  method: "handeye_park"
  date: "2026-12-13"
  samples: 15
  residual_rotation_deg: 0.08
  residual_translation_mm: 1.2
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_for(const std::string& text) {
  Calibration c;
  return parse_calibration(text, "calib.yaml", &c).message();
}

TEST(CalibrationFile, ParsesAGoodFile) {
  Calibration c;
  ASSERT_TRUE(parse_calibration(kGood, "calib.yaml", &c).is_ok());
  EXPECT_EQ(c.camera_name, "d435_front");
  EXPECT_EQ(c.color.width, 640);
  EXPECT_EQ(c.color.model, DistortionModel::kInverseBrownConrady);
  EXPECT_DOUBLE_EQ(c.color.fy, 610.649);
  EXPECT_DOUBLE_EQ(c.depth_scale_m, 0.001);
  EXPECT_DOUBLE_EQ(c.T_color_depth.translation().x(), 0.0146);
  EXPECT_DOUBLE_EQ(c.T_base_cam(1, 0), -1.0) << "rotation rows are rows";
  EXPECT_DOUBLE_EQ(c.T_base_cam.translation().z(), 0.62);
  EXPECT_EQ(c.base_extrinsic.method, "handeye_park");
  EXPECT_EQ(c.base_extrinsic.samples, 15);
  ASSERT_TRUE(c.base_extrinsic.residual_translation_mm.has_value());
  EXPECT_DOUBLE_EQ(*c.base_extrinsic.residual_translation_mm, 1.2);
}

TEST(CalibrationFile, WriteReadIsLossless) {
  Calibration a;
  ASSERT_TRUE(parse_calibration(kGood, "calib.yaml", &a).is_ok());
  // Values without short decimal forms, to catch any precision loss in the writer.
  a.color.fx = 612.40512345678901;
  a.color.coeffs = {-0.0553, 0.0651, 1.0 / 3.0, -2e-5, 1e-300};
  a.T_base_cam.linear() = Eigen::AngleAxisd(0.123456789, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  a.T_base_cam.translation() << 0.1 / 3, -0.7, 1.0 / 7;
  a.base_extrinsic.residual_rotation_deg.reset();
  a.camera_name = "cam \"quoted\" name";
  const std::string path = ::testing::TempDir() + "pointact_calib_roundtrip.yaml";
  ASSERT_TRUE(save_calibration(path, a).is_ok());
  Calibration b;
  ASSERT_TRUE(load_calibration(path, &b).is_ok());
  EXPECT_EQ(b.camera_name, a.camera_name);
  EXPECT_EQ(b.color.fx, a.color.fx);
  EXPECT_EQ(b.color.coeffs, a.color.coeffs);
  EXPECT_EQ(b.T_base_cam.matrix(), a.T_base_cam.matrix());
  EXPECT_EQ(b.T_color_depth.matrix(), a.T_color_depth.matrix());
  EXPECT_FALSE(b.base_extrinsic.residual_rotation_deg.has_value());
  EXPECT_EQ(b.base_extrinsic.residual_translation_mm, a.base_extrinsic.residual_translation_mm);
  EXPECT_EQ(calibration_to_yaml(b), calibration_to_yaml(a));
  std::remove(path.c_str());
}

struct Malformed {
  const char* what;
  std::string text;
  std::vector<std::string> message_contains;
};

TEST(CalibrationFile, MalformedFilesGiveMessagesNamingFieldExpectedAndFound) {
  const std::vector<Malformed> cases = {
      {"not YAML", "format_version: 1\ncolor: [unclosed\n", {"calib.yaml:", "not valid YAML"}},
      {"missing field", replaced(kGood, "  fy: 610.649\n", ""), {"'color.fy'", "missing"}},
      {"negative focal length",
       replaced(kGood, "fx: 612.405", "fx: -612.405"),
       {"calib.yaml:6:", "'color.fx'", "expected a positive number", "found '-612.405'"}},
      {"unknown model",
       replaced(kGood, "model: inverse_brown_conrady", "model: plumb_bob"),
       {"'color.model'", "expected one of none, brown_conrady", "found 'plumb_bob'"}},
      {"projection-only model",
       replaced(kGood, "model: inverse_brown_conrady", "model: modified_brown_conrady"),
       {"'color.model'", "can only project, not deproject"}},
      {"duplicate key",
       replaced(kGood, "  fy: 610.649\n", "  fy: 610.649\n  fx: 600\n"),
       {"'color.fx' appears twice (lines 6 and 8)"}},
      {"rotation not orthonormal",
       replaced(kGood, "- [-1, 0, 0]", "- [-1, 0.2, 0]"),
       {"'T_base_cam.rotation'", "expected a rotation matrix", "found max |RᵀR − I|"}},
      {"reflection", replaced(kGood, "- [-1, 0, 0]", "- [1, 0, 0]"), {"'T_base_cam.rotation'", "det = -1"}},
      {"wrong coefficient count",
       replaced(kGood, "coeffs: [0, 0, 0, 0, 0]", "coeffs: [0, 0, 0, 0]"),
       {"'color.coeffs'", "expected a sequence of 5 numbers", "found a sequence of 4 items"}},
      {"unknown key",
       replaced(kGood, "  source: \"factory\"\n", "  source: \"factory\"\n  fxx: 3\n"),
       {"unknown field 'color.fxx'"}},
      {"NaN value", replaced(kGood, "ppx: 314.251", "ppx: .nan"), {"'color.ppx'", "expected a number", "'.nan'"}},
      {"text for a number", replaced(kGood, "ppy: 237.778", "ppy: centre"), {"'color.ppy'", "found 'centre'"}},
      {"zero width",
       replaced(kGood, "width: 640", "width: 0"),
       {"'color.width'", "expected an integer in [1, 65535]", "found '0'"}},
      {"wrong version",
       replaced(kGood, "format_version: 1", "format_version: 2"),
       {"'format_version'", "expected 1, found 2"}},
      {"depth scale in mm",
       replaced(kGood, "scale_m: 0.001", "scale_m: 1"),
       {"'depth.scale_m'", "metres per z16 unit"}},
      {"translation too short",
       replaced(kGood, "translation_m: [0.9, 0.05, 0.62]", "translation_m: [0.9, 0.05]"),
       {"'T_base_cam.translation_m'", "expected a sequence of 3 numbers"}},
      {"empty file", "", {"empty calibration file"}},
      {"not a mapping", "- 1\n- 2\n", {"document: expected a mapping"}},
  };
  for (const auto& c : cases) {
    const std::string err = error_for(c.text);
    ASSERT_FALSE(err.empty()) << c.what << " was accepted";
    for (const auto& part : c.message_contains) {
      EXPECT_NE(err.find(part), std::string::npos) << c.what << ": '" << part << "' not in: " << err;
    }
  }
}

TEST(CalibrationFile, MissingFileIsNamed) {
  Calibration c;
  const std::string err = load_calibration("/nonexistent/dir/calib.yaml", &c).message();
  EXPECT_NE(err.find("/nonexistent/dir/calib.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
}

}  // namespace
}  // namespace pointact::geometry
