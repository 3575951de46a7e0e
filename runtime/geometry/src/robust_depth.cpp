#include "pointact/geometry/robust_depth.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace pointact::geometry {
namespace {

// Median of values[0, n) (reorders them); n > 0. Even n: mean of the two middle values.
double median_in_place(double* values, int n) {
  const int mid = n / 2;
  std::nth_element(values, values + mid, values + n);
  const double upper = values[mid];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(values, values + mid);
  return 0.5 * (lower + upper);
}

}  // namespace

GeomStatus robust_depth_at(const DepthImageView& depth, int u, int v, const RobustDepthParams& p, RobustDepth* out) {
  *out = RobustDepth{};
  if (p.window_px < 1 || p.window_px > kMaxWindowPx || p.window_px % 2 == 0 || !(p.min_valid_fraction >= 0) ||
      p.min_valid_fraction > 1 || !std::isfinite(p.mad_k) || !(p.min_depth_m >= 0) ||
      !(p.max_depth_m > p.min_depth_m)) {
    return GeomStatus::kInvalidParams;
  }
  if (depth.data == nullptr || depth.width <= 0 || depth.height <= 0 || depth.stride_px < depth.width ||
      !(depth.depth_scale_m > 0) || !std::isfinite(depth.depth_scale_m)) {
    return GeomStatus::kInvalidParams;
  }
  if (!depth.contains(u, v)) return GeomStatus::kOutsideImage;

  const int half = p.window_px / 2;
  int u0 = u - half, u1 = u + half, v0 = v - half, v1 = v + half;
  const bool crosses = u0 < 0 || v0 < 0 || u1 >= depth.width || v1 >= depth.height;
  if (crosses && !p.clip_window_at_border) return GeomStatus::kWindowOutsideImage;
  u0 = std::max(u0, 0);
  v0 = std::max(v0, 0);
  u1 = std::min(u1, depth.width - 1);
  v1 = std::min(v1, depth.height - 1);

  std::array<double, kMaxWindowPx * kMaxWindowPx> z;
  std::array<double, kMaxWindowPx * kMaxWindowPx> scratch;
  int n = 0;
  for (int vv = v0; vv <= v1; ++vv) {
    for (int uu = u0; uu <= u1; ++uu) {
      const std::uint16_t raw = depth.raw(uu, vv);
      ++out->window_count;
      if (raw != 0) z[n++] = raw * depth.depth_scale_m;
    }
  }
  out->valid_count = n;
  out->valid_fraction = static_cast<double>(n) / out->window_count;
  if (n == 0) return GeomStatus::kNoValidDepth;
  if (out->valid_fraction < p.min_valid_fraction) return GeomStatus::kLowCoverage;

  std::copy(z.begin(), z.begin() + n, scratch.begin());
  const double med = median_in_place(scratch.data(), n);
  int inliers = n;
  if (p.mad_k > 0) {
    for (int i = 0; i < n; ++i) scratch[i] = std::fabs(z[i] - med);
    const double mad = median_in_place(scratch.data(), n);
    // Depth is quantised: never reject within one depth unit of the median.
    const double bound = std::max(p.mad_k * 1.4826 * mad, depth.depth_scale_m);
    inliers = 0;
    for (int i = 0; i < n; ++i) {
      if (std::fabs(z[i] - med) <= bound) scratch[inliers++] = z[i];
    }
  } else {
    std::copy(z.begin(), z.begin() + n, scratch.begin());
  }
  out->inlier_count = inliers;
  if (inliers == 0) return GeomStatus::kLowCoverage;  // only possible with mad_k < 1/1.4826
  out->depth_m = median_in_place(scratch.data(), inliers);
  if (out->depth_m < p.min_depth_m || out->depth_m > p.max_depth_m) return GeomStatus::kDepthOutOfRange;
  return GeomStatus::kOk;
}

}  // namespace pointact::geometry
