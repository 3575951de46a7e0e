#include "pointact/calibration/synthetic.h"

#include <cmath>
#include <cstdio>

namespace pointact::calibration {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Eigen::Matrix3d rot(double rx_deg, double ry_deg, double rz_deg) {
  return (Eigen::AngleAxisd(rz_deg * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(ry_deg * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rx_deg * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A board pose facing the camera: its centre at `centre_cam`, tilted by (rx, ry, rz) from fronto-parallel.
geometry::Isometry3d board_facing(const BoardSpec& b, const Eigen::Vector3d& centre_cam, double rx, double ry,
                                  double rz) {
  const Eigen::Matrix3d R = rot(rx, ry, rz);  // board +z (into the board) along camera +z when untilted
  const Eigen::Vector3d half(b.width_m() / 2, b.height_m() / 2, 0);
  return geometry::make_transform(R, centre_cam - R * half);
}

}  // namespace

std::vector<geometry::Isometry3d> intrinsics_view_poses(const BoardSpec& board, const geometry::Intrinsics& k,
                                                        int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<geometry::Isometry3d> out;
  for (int i = 0; i < count; ++i) {
    const double z = 0.35 + 0.35 * (i % 4) / 3.0 + 0.03 * u(rng);
    // Spread the centre over the image (a grid walk plus jitter), so the edges constrain the distortion.
    const double gx = ((i * 7) % 5 - 2) / 2.0, gy = ((i * 3) % 3 - 1);
    const double cx = (gx * 0.28 * k.width + 0.04 * k.width * u(rng)) / k.fx * z;
    const double cy = (gy * 0.25 * k.height + 0.04 * k.height * u(rng)) / k.fy * z;
    out.push_back(board_facing(board, Eigen::Vector3d(cx, cy, z), 35 * u(rng), 35 * u(rng), 20 * u(rng)));
  }
  return out;
}

geometry::Isometry3d synthetic_T_base_cam() {
  // Optical frame: +z forward, +x right, +y down.
  const Eigen::Vector3d eye(1.35, 0.0, 0.55), target(0.6, 0.0, 0.0);
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  return geometry::make_transform(R, eye);
}

HandEyeTruth make_handeye_dataset(HandEyeSetup setup, const BoardSpec& board, int count, double robot_noise_mm,
                                  double robot_noise_deg, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  HandEyeTruth t;
  t.setup = setup;
  if (setup == HandEyeSetup::kEyeToHand) {
    t.X = synthetic_T_base_cam();
    // Board 6 cm beyond the flange, tilted: a bracket on the gripper.
    t.Y = geometry::make_transform(rot(10, -15, 30), Eigen::Vector3d(0.02, -0.03, 0.06));
  } else {
    t.X = geometry::make_transform(rot(-5, 8, 90), Eigen::Vector3d(0.07, 0.0, 0.04));   // camera on the wrist
    t.Y = geometry::make_transform(rot(180, 0, 12), Eigen::Vector3d(0.55, -0.1, 0.0));  // board on the table
  }
  for (int i = 0; i < count; ++i) {
    const double z = 0.45 + 0.2 * u(rng);
    const Eigen::Vector3d centre(0.06 * u(rng), 0.05 * u(rng), z);
    // Tilts spread over all three axes (hand-eye needs rotations about different axes).
    const geometry::Isometry3d C = board_facing(board, centre, 30 * u(rng), 30 * u(rng), 40 * u(rng));
    t.T_cam_board.push_back(C);
    geometry::Isometry3d T_base_tcp;
    if (setup == HandEyeSetup::kEyeToHand) {
      T_base_tcp = t.X * C * t.Y.inverse();  // T_base_tcp · T_tcp_board = T_base_cam · T_cam_board
    } else {
      T_base_tcp = t.Y * C.inverse() * t.X.inverse();  // T_base_tcp · T_tcp_cam · T_cam_board = T_base_board
    }
    const Eigen::Vector3d dr(n(rng), n(rng), n(rng)), dt(n(rng), n(rng), n(rng));
    const Eigen::Matrix3d Rn = rot(robot_noise_deg * dr.x(), robot_noise_deg * dr.y(), robot_noise_deg * dr.z());
    T_base_tcp =
        geometry::make_transform(Rn * T_base_tcp.rotation(), T_base_tcp.translation() + 1e-3 * robot_noise_mm * dt);
    PoseSample s;
    char name[32];
    std::snprintf(name, sizeof name, "pose_%03d.png", i);
    s.image = name;
    s.T_base_tcp = T_base_tcp;
    t.robot.push_back(s);
  }
  return t;
}

}  // namespace pointact::calibration
