// The rig's tabletop world: a table, graspable boxes and cylinders, placement regions (a plate, a
// tray), and a D435-like camera at a fixed pose. Ground truth for everything the demo, the tests and
// the benchmarks check: object poses, true surface points along any camera ray.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::rig {

enum class Shape : std::uint8_t { kBox, kCylinder };

struct Body {
  std::string name;  ///< "red cube", "plate", …
  Shape shape = Shape::kBox;
  Eigen::Vector3d size_m{0.05, 0.05, 0.05};  ///< box: x, y, z extents; cylinder: diameter, diameter, height
  geometry::Isometry3d T_base_body = geometry::Isometry3d::Identity();  ///< body centre in the base frame
  Eigen::Vector3f rgb{0.8f, 0.2f, 0.2f};
  bool graspable = false;        ///< objects; regions are not
  bool region = false;           ///< placement region (plate, tray)
  std::uint8_t instance_id = 0;  ///< value in the instance mask (0 = background / table)
};

struct Scene {
  std::vector<Body> bodies;                                            ///< bodies[0] is the table
  geometry::Intrinsics color;                                          ///< D435 colour 640 × 480 (camera.md §3)
  geometry::Isometry3d T_base_cam = geometry::Isometry3d::Identity();  ///< colour optical frame
  double table_top_z_m = 0.0;

  int find(const std::string& name) const;
};

/// The demo's table: table top at z = 0 (base frame: x forward, z up), a red cube, a green box, a blue
/// cylinder, a plate and a tray; the camera 0.75 m in front of the table centre, 0.55 m up, pitched
/// down. `objects_shift_m` moves the graspable objects (position perturbation).
Scene make_tabletop_scene(const Eigen::Vector2d& objects_shift_m = Eigen::Vector2d::Zero());

/// The calibration file of the rig's camera: its true intrinsics and pose (what pointactd reads in the
/// demo and in recorded replay folders).
geometry::Calibration ground_truth_calibration(const Scene& scene);

/// Nearest intersection of the ray from the camera through pixel (u, v) with the scene (analytic, for
/// ground truth). False if the ray hits nothing. *instance gets the body's id.
bool raycast(const Scene& scene, double u, double v, Eigen::Vector3d* p_base_m, int* body_index);

/// Top-centre of a body (where a placement region's point lies, and where a grasp aims).
Eigen::Vector3d top_center(const Body& b);

}  // namespace pointact::rig
