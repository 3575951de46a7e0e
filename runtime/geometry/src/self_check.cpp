#include "pointact/geometry/self_check.h"

#include <cmath>
#include <cstdio>

#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/camera_model.h"
#include "pointact/geometry/lift.h"

namespace pointact::geometry {
namespace {

Intrinsics d435_color(DistortionModel model, std::array<double, 5> coeffs) { return d435_color_640x480(model, coeffs); }

std::string format(const char* fmt, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

bool plane_point_at_pixel(const Intrinsics& k, const Eigen::Vector2d& uv_px, const Eigen::Vector3d& n_cam,
                          double offset_m, Eigen::Vector3d* p_cam_m) {
  Eigen::Vector3d ray;
  if (deproject(k, uv_px, 1.0, &ray) != GeomStatus::kOk) return false;
  const double denom = n_cam.dot(ray);
  if (std::fabs(denom) < 1e-12) return false;
  const double z = offset_m / denom;
  if (!(z > 0)) return false;
  *p_cam_m = z * ray;
  return true;
}

std::vector<std::uint16_t> render_plane_depth(const Intrinsics& k, const Eigen::Vector3d& n_cam, double offset_m,
                                              double depth_scale_m) {
  std::vector<std::uint16_t> img(static_cast<std::size_t>(k.width) * k.height, 0);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      Eigen::Vector3d p;
      if (!plane_point_at_pixel(k, Eigen::Vector2d(u, v), n_cam, offset_m, &p)) continue;
      const double raw = std::round(p.z() / depth_scale_m);
      if (raw >= 1 && raw <= 65535) img[static_cast<std::size_t>(v) * k.width + u] = static_cast<std::uint16_t>(raw);
    }
  }
  return img;
}

SelfCheckReport run_geometry_self_check() {
  SelfCheckReport report;
  report.ok = true;

  struct Case {
    const char* name;
    Intrinsics k;
  };
  const Case cases[] = {
      {"none", d435_color(DistortionModel::kNone, {})},
      {"brown_conrady", d435_color(DistortionModel::kBrownConrady, {-0.055, 0.065, 0.0008, -0.0006, -0.02})},
      {"inverse_brown_conrady",
       d435_color(DistortionModel::kInverseBrownConrady, {-0.055, 0.065, 0.0008, -0.0006, -0.02})},
      {"ftheta", d435_color(DistortionModel::kFTheta, {0.92, 0, 0, 0, 0})},
      {"kannala_brandt4", d435_color(DistortionModel::kKannalaBrandt4, {-0.0074, 0.0414, -0.0386, 0.0068, 0})},
  };
  for (const Case& c : cases) {
    double worst = 0;
    bool failed = false;
    for (int v = 0; v < c.k.height; v += 16) {
      for (int u = 0; u < c.k.width; u += 16) {
        Eigen::Vector3d p;
        Eigen::Vector2d back;
        if (deproject(c.k, Eigen::Vector2d(u, v), 1.0, &p) != GeomStatus::kOk ||
            project(c.k, p, &back) != GeomStatus::kOk) {
          failed = true;
          continue;
        }
        worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
      }
    }
    const bool pass = !failed && worst <= kDeprojectTolerancePx;
    report.ok = report.ok && pass;
    report.lines.push_back(std::string(pass ? "ok   " : "FAIL ") + "round trip " + c.name +
                           format(": max %.2e px over the image", worst));
  }

  // A tilted table plane about 0.8 m in front of the camera, lifted into a base frame 1 m away.
  const Intrinsics k = cases[1].k;
  const Eigen::Vector3d n_cam = Eigen::Vector3d(0.0, -0.45, 1.0).normalized();
  const double offset_m = 0.8;
  const double scale_m = 0.0001;
  const std::vector<std::uint16_t> depth = render_plane_depth(k, n_cam, offset_m, scale_m);
  const DepthImageView view{depth.data(), k.width, k.height, k.width, scale_m};
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(-2.1, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Isometry3d T_base_cam = make_transform(R, Eigen::Vector3d(0.55, -0.10, 0.62));
  double worst_mm = 0;
  int lifted = 0;
  for (int v = 40; v < k.height - 40; v += 50) {
    for (int u = 40; u < k.width - 40; u += 50) {
      LiftResult r;
      Eigen::Vector3d truth_cam;
      if (lift(Eigen::Vector2d(u, v), view, k, T_base_cam, RobustDepthParams{}, &r) != GeomStatus::kOk ||
          !plane_point_at_pixel(k, Eigen::Vector2d(u, v), n_cam, offset_m, &truth_cam)) {
        report.ok = false;
        continue;
      }
      ++lifted;
      worst_mm = std::max(worst_mm, 1000 * (r.p_base_m - T_base_cam * truth_cam).norm());
    }
  }
  const bool lift_ok = lifted > 0 && worst_mm <= 0.5;
  report.ok = report.ok && lift_ok;
  report.lines.push_back(std::string(lift_ok ? "ok   " : "FAIL ") +
                         format("lift of a tilted plane: %.0f points, max error %.3f mm", lifted, worst_mm));
  return report;
}

}  // namespace pointact::geometry
