#include "pointact/geometry/camera_fixtures.h"

namespace pointact::geometry {

Intrinsics d435_color_640x480(DistortionModel model, const std::array<double, 5>& coeffs) {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 612.405;
  k.fy = 610.649;
  k.ppx = 314.251;
  k.ppy = 237.778;
  k.model = model;
  k.coeffs = coeffs;
  return k;
}

}  // namespace pointact::geometry
