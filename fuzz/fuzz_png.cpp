// The PNG reader of replay folders (16-bit depth, 8-bit colour): any file content. Images above 4 Mpx
// are not decoded (the reader's callers size buffers from the calibration, never from the file).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "memfd_input.h"
#include "pointact/sensors/png_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pointact::fuzz::MemfdInput in(data, size);
  if (!in.ok()) return 0;
  pointact::sensors::PngInfo info;
  if (pointact::sensors::read_png_info(in.path, &info).is_ok() && info.width > 0 && info.height > 0 &&
      static_cast<std::int64_t>(info.width) * info.height <= 4'000'000) {
    const std::size_t px = static_cast<std::size_t>(info.width) * info.height;
    std::vector<std::uint16_t> depth(px);
    std::vector<std::uint8_t> rgb(px * 3);
    (void)pointact::sensors::read_png_z16(in.path, info.width, info.height, depth.data());
    (void)pointact::sensors::read_png_rgb8(in.path, info.width, info.height, rgb.data());
  }
  return 0;
}
