// JPEG compression of color frames for the VLM (libjpeg-turbo's libjpeg API, linked statically),
// straight into a fixed output buffer such as CompressedImage.data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace pointact::sensors {

/// Compresses `rgb` (width × height × 3) at `quality` (1..100) into out[0, capacity). Returns the byte
/// count, or 0 with *error set (e.g. the JPEG would not fit).
std::size_t encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality, std::uint8_t* out,
                        std::size_t capacity, std::string* error);

}  // namespace pointact::sensors
