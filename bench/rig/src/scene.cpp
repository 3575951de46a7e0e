#include "pointact/rig/scene.h"

#include <cmath>
#include <limits>
#include <utility>

#include "pointact/geometry/camera_fixtures.h"

namespace pointact::rig {

int Scene::find(const std::string& name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {
Body body(const std::string& name, Shape s, Eigen::Vector3d size, const Eigen::Vector3d& center, Eigen::Vector3f rgb,
          double yaw_rad, bool graspable, bool region, int id) {
  Body b;
  b.name = name;
  b.shape = s;
  b.size_m = std::move(size);
  b.T_base_body =
      geometry::make_transform(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(), center);
  b.rgb = std::move(rgb);
  b.graspable = graspable;
  b.region = region;
  b.instance_id = static_cast<std::uint8_t>(id);
  return b;
}
}  // namespace

Scene make_tabletop_scene(const Eigen::Vector2d& shift) {
  Scene s;
  // The D435 colour fixture; the SDK reports inverse Brown-Conrady (zero coefficients) for this stream.
  s.color = geometry::d435_color_640x480(geometry::DistortionModel::kInverseBrownConrady);
  // Table: 1.2 × 0.8 m, top at z = 0, centred at x = 0.6 (in front of the robot base).
  s.bodies.push_back(
      body("table", Shape::kBox, {0.8, 1.2, 0.04}, {0.6, 0.0, -0.02}, {0.55f, 0.45f, 0.35f}, 0, false, false, 0));
  const Eigen::Vector3d d(shift.x(), shift.y(), 0);
  s.bodies.push_back(body("red cube", Shape::kBox, {0.05, 0.05, 0.05}, Eigen::Vector3d(0.55, 0.12, 0.025) + d,
                          {0.85f, 0.15f, 0.12f}, 0.3, true, false, 1));
  s.bodies.push_back(body("green box", Shape::kBox, {0.08, 0.05, 0.06}, Eigen::Vector3d(0.65, -0.05, 0.03) + d,
                          {0.2f, 0.7f, 0.25f}, -0.5, true, false, 2));
  s.bodies.push_back(body("blue cylinder", Shape::kCylinder, {0.05, 0.05, 0.09},
                          Eigen::Vector3d(0.48, -0.15, 0.045) + d, {0.15f, 0.3f, 0.85f}, 0, true, false, 3));
  s.bodies.push_back(
      body("plate", Shape::kCylinder, {0.2, 0.2, 0.012}, {0.7, 0.25, 0.006}, {0.92f, 0.92f, 0.9f}, 0, false, true, 4));
  s.bodies.push_back(
      body("tray", Shape::kBox, {0.22, 0.16, 0.02}, {0.78, -0.22, 0.01}, {0.3f, 0.3f, 0.32f}, 0.2, false, true, 5));
  // Camera: at (1.35, 0, 0.55) looking back at the table centre (0.6, 0, 0): a front view, as the
  // paper's VLM sees it.
  const Eigen::Vector3d eye(1.35, 0.0, 0.55), at(0.6, 0.0, 0.0);
  const Eigen::Vector3d z = (at - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  s.T_base_cam = geometry::make_transform(R, eye);
  return s;
}

Eigen::Vector3d top_center(const Body& b) { return b.T_base_body * Eigen::Vector3d(0, 0, b.size_m.z() / 2); }

namespace {
// Ray (o + t d) against an axis-aligned box / upright cylinder in the body frame; returns t or inf.
double hit_body(const Body& b, const Eigen::Vector3d& o_base, const Eigen::Vector3d& d_base) {
  const geometry::Isometry3d T_body_base = b.T_base_body.inverse();
  const Eigen::Vector3d o = T_body_base * o_base, d = T_body_base.linear() * d_base;
  const Eigen::Vector3d h = b.size_m / 2;
  constexpr double inf = std::numeric_limits<double>::infinity();
  double best = inf;
  if (b.shape == Shape::kBox) {
    double t0 = -inf, t1 = inf;
    for (int i = 0; i < 3; ++i) {
      if (std::fabs(d[i]) < 1e-15) {
        if (std::fabs(o[i]) > h[i]) return inf;
        continue;
      }
      double a = (-h[i] - o[i]) / d[i], c = (h[i] - o[i]) / d[i];
      if (a > c) std::swap(a, c);
      t0 = std::max(t0, a);
      t1 = std::min(t1, c);
    }
    if (t0 <= t1 && t0 > 0) best = t0;
  } else {
    const double r = h.x();
    // Caps.
    for (double zc : {h.z(), -h.z()}) {
      if (std::fabs(d.z()) > 1e-15) {
        const double t = (zc - o.z()) / d.z();
        const Eigen::Vector3d p = o + t * d;
        if (t > 0 && p.x() * p.x() + p.y() * p.y() <= r * r) best = std::min(best, t);
      }
    }
    // Side.
    const double A = d.x() * d.x() + d.y() * d.y(), B = 2 * (o.x() * d.x() + o.y() * d.y()),
                 C = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = B * B - 4 * A * C;
    if (A > 1e-15 && disc >= 0) {
      for (double t : {(-B - std::sqrt(disc)) / (2 * A), (-B + std::sqrt(disc)) / (2 * A)}) {
        if (t > 0 && std::fabs(o.z() + t * d.z()) <= h.z()) best = std::min(best, t);
      }
    }
  }
  return best;
}
}  // namespace

bool raycast(const Scene& s, double u, double v, Eigen::Vector3d* p_base_m, int* body_index) {
  const Eigen::Vector3d d_cam((u - s.color.ppx) / s.color.fx, (v - s.color.ppy) / s.color.fy, 1.0);
  const Eigen::Vector3d o = s.T_base_cam.translation(), d = s.T_base_cam.linear() * d_cam;
  double best = std::numeric_limits<double>::infinity();
  int idx = -1;
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    const double t = hit_body(s.bodies[i], o, d);
    if (t < best) best = t, idx = static_cast<int>(i);
  }
  if (idx < 0) return false;
  *p_base_m = o + best * d;
  *body_index = idx;
  return true;
}

geometry::Calibration ground_truth_calibration(const Scene& scene) {
  geometry::Calibration cal;
  cal.camera_name = "rig_d435";
  cal.color = scene.color;
  cal.intrinsics_source = "rig ground truth";
  cal.T_base_cam = scene.T_base_cam;
  cal.base_extrinsic.method = "rig ground truth";
  return cal;
}

}  // namespace pointact::rig
