// A non-owning view of a z16 depth image (RealSense Z16: little-endian uint16, metres = raw × scale,
// raw 0 = no data). For the lift, depth must be aligned to the colour image the pixel came from.
#pragma once

#include <cstdint>

namespace pointact::geometry {

struct DepthImageView {
  const std::uint16_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride_px = 0;  ///< pixels between row starts (>= width)
  double depth_scale_m = 0.001;

  std::uint16_t raw(int u, int v) const { return data[v * stride_px + u]; }
  bool contains(int u, int v) const { return u >= 0 && v >= 0 && u < width && v < height; }
};

}  // namespace pointact::geometry
