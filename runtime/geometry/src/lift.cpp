#include "pointact/geometry/lift.h"

#include <algorithm>
#include <cmath>

namespace pointact::geometry {

GeomStatus lift(const Eigen::Vector2d& uv_px, const DepthImageView& depth_aligned, const Intrinsics& intrinsics,
                const Isometry3d& T_base_cam, const RobustDepthParams& params, LiftResult* out) {
  *out = LiftResult{};
  if (!uv_px.allFinite() || !T_base_cam.matrix().allFinite()) return GeomStatus::kNonFinite;
  if (const GeomStatus s = validate_intrinsics(intrinsics); s != GeomStatus::kOk) return s;
  if (depth_aligned.width != intrinsics.width || depth_aligned.height != intrinsics.height) {
    return GeomStatus::kSizeMismatch;
  }
  // Pixel centres are integers, so pixel i covers [i − 0.5, i + 0.5). The range is checked in double
  // first: converting 1e300 to int is undefined behaviour, not a large number.
  if (!(uv_px.x() >= -0.5 && uv_px.x() < depth_aligned.width - 0.5 && uv_px.y() >= -0.5 &&
        uv_px.y() < depth_aligned.height - 0.5)) {
    return GeomStatus::kOutsideImage;
  }
  const int u = static_cast<int>(std::floor(uv_px.x() + 0.5));
  const int v = static_cast<int>(std::floor(uv_px.y() + 0.5));
  if (!depth_aligned.contains(u, v)) return GeomStatus::kOutsideImage;
  if (const GeomStatus s = robust_depth_at(depth_aligned, u, v, params, &out->depth); s != GeomStatus::kOk) {
    return s;
  }
  if (const GeomStatus s = deproject(intrinsics, uv_px, out->depth.depth_m, &out->p_cam_m); s != GeomStatus::kOk) {
    return s;
  }
  out->p_base_m = T_base_cam * out->p_cam_m;
  return GeomStatus::kOk;
}

GeomStatus normalized_to_pixel(double x_norm, double y_norm, int width, int height, Eigen::Vector2d* uv_px) {
  if (!std::isfinite(x_norm) || !std::isfinite(y_norm)) return GeomStatus::kNonFinite;
  if (width <= 0 || height <= 0) return GeomStatus::kInvalidParams;
  if (x_norm < 0 || x_norm > 1000 || y_norm < 0 || y_norm > 1000) return GeomStatus::kOutsideImage;
  const double u = std::clamp(x_norm / 1000.0 * width - 0.5, 0.0, width - 1.0);
  const double v = std::clamp(y_norm / 1000.0 * height - 0.5, 0.0, height - 1.0);
  *uv_px = {u, v};
  return GeomStatus::kOk;
}

}  // namespace pointact::geometry
