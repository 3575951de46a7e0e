// The device model's "pointact" metadata and the normalisation statistics (JSON, strict).
#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/models/device_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pointact::models::DeviceModelInfo info;
  const pointact::Status st = pointact::models::parse_device_model_metadata(text, "fuzz", &info);
  if (st.is_ok() && (info.dims.hidden <= 0 || info.dims.horizon <= 0)) __builtin_trap();  // accepted means sane
  pointact::models::Normalization n;
  (void)pointact::models::parse_normalization(text, &n);
  return 0;
}
