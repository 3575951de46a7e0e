// The calibration file (YAML): any text.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/geometry/calibration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pointact::geometry::Calibration c;
  const pointact::Status st = pointact::geometry::parse_calibration(text, "fuzz.yaml", &c);
  if (st.is_ok() && !(c.color.fx > 0 && std::isfinite(c.color.fx) && c.depth_scale_m > 0)) __builtin_trap();
  return 0;
}
