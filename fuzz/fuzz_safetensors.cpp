// The safetensors reader (header JSON, offsets, alignment, tiling) and, for a "pointact" metadata
// entry, the device-model metadata on top: any file content.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/models/device_model.h"
#include "pointact/models/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memfd_create("fuzz.safetensors", 0);
  if (fd < 0) return 0;
  if (size > 0 && write(fd, data, size) != static_cast<ssize_t>(size)) {
    close(fd);
    return 0;
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  std::string error;
  auto file = pointact::models::SafetensorsFile::open(path, &error);
  if (file) {
    std::size_t bytes = 0;
    for (const auto& t : file->tensors()) {
      // Every accepted tensor lies inside the mapping: touching its first and last byte must be safe.
      if (t.bytes > 0)
        bytes += static_cast<const std::uint8_t*>(t.data)[0] + static_cast<const std::uint8_t*>(t.data)[t.bytes - 1];
    }
    if (const auto it = file->metadata().find("pointact"); it != file->metadata().end()) {
      pointact::models::DeviceModelInfo info;
      (void)pointact::models::parse_device_model_metadata(it->second, path, &info);
    }
    (void)bytes;
  } else if (error.empty()) {
    __builtin_trap();  // a refusal always says why
  }
  close(fd);
  return 0;
}
