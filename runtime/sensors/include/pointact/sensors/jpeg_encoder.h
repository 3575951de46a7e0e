// JPEG compression of color frames for the VLM (libjpeg-turbo's libjpeg API, linked statically),
// straight into a fixed output buffer such as CompressedImage.data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/core/status.h"

namespace pointact::sensors {

/// Compresses `rgb` (width × height × 3) at `quality` (1..100) into out[0, capacity); *written gets the
/// byte count (0 on an error, e.g. a JPEG that would not fit).
Status encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality, std::uint8_t* out, std::size_t capacity,
                   std::size_t* written);

}  // namespace pointact::sensors
