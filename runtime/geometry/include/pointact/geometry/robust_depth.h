// Robust depth at a pixel: median of the valid (non-zero) depths in a square window, with a minimum
// valid fraction and MAD outlier rejection, so holes and foreground/background mixing at object edges
// do not become a bogus 3D point. Allocation-free (the window lives on the stack).
#pragma once

#include "pointact/geometry/depth_image.h"
#include "pointact/geometry/status.h"

namespace pointact::geometry {

struct RobustDepthParams {
  int window_px = 7;                ///< odd side length, 1..kMaxWindowPx
  double min_valid_fraction = 0.5;  ///< of the window's pixels that must hold data
  double mad_k = 3.0;               ///< reject |z − median| > mad_k · 1.4826 · MAD; <= 0 disables
  double min_depth_m = 0.1;         ///< answers outside [min, max] are kDepthOutOfRange
  double max_depth_m = 10.0;
  bool clip_window_at_border = false;  ///< false: a window crossing the border is kWindowOutsideImage
};

inline constexpr int kMaxWindowPx = 31;

struct RobustDepth {
  double depth_m = 0;    ///< median of the inliers
  int window_count = 0;  ///< pixels examined (after clipping)
  int valid_count = 0;   ///< non-zero among them
  int inlier_count = 0;  ///< valid and within the MAD bound
  double valid_fraction = 0;
};

/// Robust depth at integer pixel (u, v). `out` is filled as far as known even on failure (counts).
GeomStatus robust_depth_at(const DepthImageView& depth, int u, int v, const RobustDepthParams& params,
                           RobustDepth* out);

}  // namespace pointact::geometry
