// The safetensors reader (header JSON, offsets, alignment, tiling) and, for a "pointact" metadata
// entry, the device-model metadata on top: any file content.
#include <cstddef>
#include <cstdint>
#include <string>

#include "memfd_input.h"
#include "pointact/models/device_model.h"
#include "pointact/models/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pointact::fuzz::MemfdInput in(data, size);
  if (!in.ok()) return 0;
  std::string error;
  auto file = pointact::models::SafetensorsFile::open(in.path, &error);
  if (!file) {
    if (error.empty()) __builtin_trap();  // a refusal always says why
    return 0;
  }
  unsigned sum = 0;
  for (const auto& t : file->tensors()) {
    // Every accepted tensor lies inside the mapping: touching its first and last byte must be safe.
    const auto* bytes = static_cast<const std::uint8_t*>(t.data);
    if (t.bytes > 0) sum += bytes[0] + bytes[t.bytes - 1];
  }
  if (const auto it = file->metadata().find("pointact"); it != file->metadata().end()) {
    pointact::models::DeviceModelInfo info;
    (void)pointact::models::parse_device_model_metadata(it->second, in.path, &info);
  }
  (void)sum;
  return 0;
}
