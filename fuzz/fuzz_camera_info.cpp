// ROS camera_info YAML as pointact-calib camera-info --import reads it: any text.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/calibration/intrinsics_calib.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pointact::geometry::Intrinsics k;
  std::string name;
  (void)pointact::calibration::parse_camera_info(text, "fuzz.yaml", &k, &name);
  return 0;
}
