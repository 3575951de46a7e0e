// PNG files of the replay folder and the rig: 16-bit gray depth (z16) and 8-bit RGB color, read into
// caller-provided buffers of the expected size. libpng is linked statically (no OpenCV in the firmware).
#pragma once

#include <cstdint>
#include <string>

#include "pointact/core/status.h"

namespace pointact::sensors {

struct PngInfo {
  int width = 0, height = 0;
  int bit_depth = 0;
  int channels = 0;  ///< 1 gray, 3 RGB, 4 RGBA
};

/// Reads only the header; an error names the file.
Status read_png_info(const std::string& path, PngInfo* info);
/// 16-bit single-channel PNG into `depth` (width × height, host byte order).
Status read_png_z16(const std::string& path, int width, int height, std::uint16_t* depth);
/// 8-bit RGB (or RGBA / gray, converted) PNG into `rgb` (width × height × 3).
Status read_png_rgb8(const std::string& path, int width, int height, std::uint8_t* rgb);
/// Writes a 16-bit gray or 8-bit RGB PNG (channels 1 with 16-bit data, or 3 with 8-bit data).
Status write_png_z16(const std::string& path, int width, int height, const std::uint16_t* depth);
Status write_png_rgb8(const std::string& path, int width, int height, const std::uint8_t* rgb);

}  // namespace pointact::sensors
