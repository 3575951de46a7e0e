// Synthetic calibration datasets with known answers: board views for intrinsics, and robot/board pose
// sets for both hand-eye setups, with optional robot pose noise. Images come from board_render.h; the
// tests and `pointact-calib synth` use these, so every command is checked against ground truth.
#pragma once

#include <random>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/calibration/handeye.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::calibration {

/// Board poses in the camera for intrinsics: 0.35–0.7 m away, tilted up to ±35°, spread over the image.
std::vector<geometry::Isometry3d> intrinsics_view_poses(const BoardSpec& board, const geometry::Intrinsics& k,
                                                        int count, unsigned seed);

struct HandEyeTruth {
  HandEyeSetup setup = HandEyeSetup::kEyeToHand;
  geometry::Isometry3d X = geometry::Isometry3d::Identity();  ///< T_base_cam (eye-to-hand) / T_tcp_cam (eye-in-hand)
  geometry::Isometry3d Y = geometry::Isometry3d::Identity();  ///< T_tcp_board / T_base_board
  std::vector<geometry::Isometry3d> T_cam_board;              ///< exact board poses (what the images show)
  std::vector<PoseSample> robot;                              ///< robot poses as reported (with noise)
};

/// `count` samples; robot poses perturbed by N(0, σ) per axis (translation in mm, rotation in degrees).
HandEyeTruth make_handeye_dataset(HandEyeSetup setup, const BoardSpec& board, int count, double robot_noise_mm,
                                  double robot_noise_deg, unsigned seed);

/// The eye-to-hand camera pose of the synthetic datasets (the rig's camera: 1.35 m out, 0.55 m up,
/// looking at (0.6, 0, 0) in the base frame).
geometry::Isometry3d synthetic_T_base_cam();

}  // namespace pointact::calibration
