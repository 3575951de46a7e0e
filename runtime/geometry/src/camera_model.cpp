#include "pointact/geometry/camera_model.h"

#include <cfloat>
#include <cmath>

namespace pointact::geometry {
namespace {

// Normalised image coordinates (x = X/Z) to distorted normalised coordinates.
Eigen::Vector2d distort(const Intrinsics& k, double x, double y) {
  const auto& c = k.coeffs;
  const double r2 = x * x + y * y;
  switch (k.model) {
    case DistortionModel::kNone:
      return {x, y};
    case DistortionModel::kBrownConrady: {
      const double radial = 1 + c[0] * r2 + c[1] * r2 * r2 + c[4] * r2 * r2 * r2;
      const double xd = x * radial + 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x);
      const double yd = y * radial + 2 * c[3] * x * y + c[2] * (r2 + 2 * y * y);
      return {xd, yd};
    }
    case DistortionModel::kModifiedBrownConrady:
    case DistortionModel::kInverseBrownConrady: {
      // The tangential term uses the radially distorted point but the undistorted r².
      const double radial = 1 + c[0] * r2 + c[1] * r2 * r2 + c[4] * r2 * r2 * r2;
      const double xr = x * radial;
      const double yr = y * radial;
      const double xd = xr + 2 * c[2] * xr * yr + c[3] * (r2 + 2 * xr * xr);
      const double yd = yr + 2 * c[3] * xr * yr + c[2] * (r2 + 2 * yr * yr);
      return {xd, yd};
    }
    case DistortionModel::kFTheta: {
      const double r = std::sqrt(r2);
      if (r < DBL_EPSILON) return {x, y};
      const double w = c[0];
      const double rd = std::atan(2 * r * std::tan(w / 2)) / w;
      return {x * rd / r, y * rd / r};
    }
    case DistortionModel::kKannalaBrandt4: {
      const double r = std::sqrt(r2);
      if (r < DBL_EPSILON) return {x, y};
      const double theta = std::atan(r);
      const double t2 = theta * theta;
      const double rd = theta * (1 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3]))));
      return {x * rd / r, y * rd / r};
    }
  }
  return {x, y};
}

bool all_coeffs_negligible(const Intrinsics& k) {
  for (double c : k.coeffs) {
    if (std::fabs(c) >= FLT_EPSILON) return false;
  }
  return true;
}

// Distorted normalised coordinates back to undistorted ones, with the SDK's iteration schemes.
GeomStatus undistort(const Intrinsics& k, double xd, double yd, double* x_out, double* y_out) {
  const auto& c = k.coeffs;
  double x = xd;
  double y = yd;
  switch (k.model) {
    case DistortionModel::kNone:
      break;
    case DistortionModel::kModifiedBrownConrady:
      return GeomStatus::kUnsupportedModel;
    case DistortionModel::kBrownConrady:
      if (all_coeffs_negligible(k)) break;
      for (int i = 0; i < 10; ++i) {
        const double r2 = x * x + y * y;
        const double icdist = 1 / (1 + ((c[4] * r2 + c[1]) * r2 + c[0]) * r2);
        const double dx = 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x);
        const double dy = 2 * c[3] * x * y + c[2] * (r2 + 2 * y * y);
        x = (xd - dx) * icdist;
        y = (yd - dy) * icdist;
      }
      break;
    case DistortionModel::kInverseBrownConrady:
      if (all_coeffs_negligible(k)) break;
      for (int i = 0; i < 10; ++i) {
        const double r2 = x * x + y * y;
        const double icdist = 1 / (1 + ((c[4] * r2 + c[1]) * r2 + c[0]) * r2);
        const double xq = x / icdist;
        const double yq = y / icdist;
        const double dx = 2 * c[2] * xq * yq + c[3] * (r2 + 2 * xq * xq);
        const double dy = 2 * c[3] * xq * yq + c[2] * (r2 + 2 * yq * yq);
        x = (xd - dx) * icdist;
        y = (yd - dy) * icdist;
      }
      break;
    case DistortionModel::kFTheta: {
      const double rd = std::sqrt(xd * xd + yd * yd);
      if (rd < FLT_EPSILON) break;
      const double w = c[0];
      if (std::fabs(w * rd) >= M_PI / 2) return GeomStatus::kNotConverged;
      const double r = std::tan(w * rd) / (2 * std::tan(w / 2));
      x = xd * r / rd;
      y = yd * r / rd;
      break;
    }
    case DistortionModel::kKannalaBrandt4: {
      const double rd = std::sqrt(xd * xd + yd * yd);
      if (rd < FLT_EPSILON) break;
      double theta = rd;
      for (int i = 0; i < 4; ++i) {
        const double t2 = theta * theta;
        const double f = theta * (1 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3])))) - rd;
        if (std::fabs(f) < FLT_EPSILON) break;
        const double df = 1 + t2 * (3 * c[0] + t2 * (5 * c[1] + t2 * (7 * c[2] + 9 * t2 * c[3])));
        theta -= f / df;
      }
      if (!(theta >= 0) || theta >= M_PI / 2) return GeomStatus::kNotConverged;
      const double r = std::tan(theta);
      x = xd * r / rd;
      y = yd * r / rd;
      break;
    }
  }
  *x_out = x;
  *y_out = y;
  return GeomStatus::kOk;
}

}  // namespace

GeomStatus project(const Intrinsics& k, const Eigen::Vector3d& p_cam_m, Eigen::Vector2d* uv_px) {
  if (!p_cam_m.allFinite()) return GeomStatus::kNonFinite;
  if (const GeomStatus s = validate_intrinsics(k); s != GeomStatus::kOk) return s;
  if (!(p_cam_m.z() > 0)) return GeomStatus::kBehindCamera;
  const Eigen::Vector2d d = distort(k, p_cam_m.x() / p_cam_m.z(), p_cam_m.y() / p_cam_m.z());
  *uv_px = {k.fx * d.x() + k.ppx, k.fy * d.y() + k.ppy};
  return uv_px->allFinite() ? GeomStatus::kOk : GeomStatus::kNonFinite;
}

GeomStatus deproject(const Intrinsics& k, const Eigen::Vector2d& uv_px, double depth_m, Eigen::Vector3d* p_cam_m) {
  if (!uv_px.allFinite() || !std::isfinite(depth_m)) return GeomStatus::kNonFinite;
  if (const GeomStatus s = validate_intrinsics(k); s != GeomStatus::kOk) return s;
  if (!(depth_m > 0)) return GeomStatus::kNoValidDepth;
  const double xd = (uv_px.x() - k.ppx) / k.fx;
  const double yd = (uv_px.y() - k.ppy) / k.fy;
  double x = 0;
  double y = 0;
  if (const GeomStatus s = undistort(k, xd, yd, &x, &y); s != GeomStatus::kOk) return s;
  if (!std::isfinite(x) || !std::isfinite(y)) return GeomStatus::kNotConverged;
  if (k.model != DistortionModel::kNone) {
    const Eigen::Vector2d back = distort(k, x, y);
    const double err_px = std::hypot((back.x() - xd) * k.fx, (back.y() - yd) * k.fy);
    if (!(err_px <= kDeprojectTolerancePx)) return GeomStatus::kNotConverged;
  }
  *p_cam_m = {depth_m * x, depth_m * y, depth_m};
  return GeomStatus::kOk;
}

}  // namespace pointact::geometry
