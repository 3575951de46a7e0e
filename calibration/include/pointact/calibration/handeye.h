// Hand-eye calibration. Eye-to-hand (camera fixed, board on the gripper: the paper's setup) gives
// T_base_cam; eye-in-hand (camera on the gripper, board fixed) gives T_gripper_cam. Board poses come from
// IPPE + LM on the detected corners; pose pairs with too little (or near half-turn) relative rotation are
// dropped; OpenCV 4.6's PARK solves, TSAI and ANDREFF cross-check; a joint least-squares step in Eigen
// refines; residuals and the per-sample board scatter (easy_handeye2's check) flag bad samples.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "pointact/calibration/board.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/geometry/rigid_transform.h"

namespace pointact::calibration {

enum class HandEyeSetup { kEyeToHand, kEyeInHand };

/// One robot pose sample: the TCP in the base frame and the board image it goes with.
struct PoseSample {
  std::string image;  ///< file name, relative to the pose file's folder
  geometry::Isometry3d T_base_tcp = geometry::Isometry3d::Identity();
};

/// Pose file, CSV with a header line: image,x_m,y_m,z_m,qx,qy,qz,qw (TCP in the base frame; unit
/// quaternion, any sign). "" on success; errors name the file and line (NaN, bad quaternion, …).
std::string parse_pose_csv(const std::string& text, const std::string& file, std::vector<PoseSample>* out);
std::string pose_csv(const std::vector<PoseSample>& samples);

/// T_cam_board from a detection (IPPE, then LM). False when the pose is not determined.
bool estimate_board_pose(const BoardDetection& d, const geometry::Intrinsics& k, geometry::Isometry3d* T_cam_board,
                         double* rms_px);

struct HandEyeOptions {
  double min_pair_rotation_deg = 5.0;     ///< pairs with less relative rotation carry no information
  double max_pair_rotation_deg = 175.0;   ///< near a half turn the axis is ill-defined
  double suspect_scatter_factor = 3.0;    ///< a sample is suspect above factor × median scatter …
  double suspect_scatter_floor_mm = 2.0;  ///< … and above this
};

struct MethodResult {
  std::string name;
  bool ok = false;
  geometry::Isometry3d X = geometry::Isometry3d::Identity();
  double rot_diff_deg = 0, trans_diff_mm = 0;  ///< against the refined result
};

struct SampleResidual {
  std::string image;
  double scatter_mm = 0, scatter_deg = 0;  ///< board pose in gripper (eye-to-hand) / base (eye-in-hand) vs the mean
  double reprojection_rms_px = 0;
  bool suspect = false;
};

struct HandEyeResult {
  HandEyeSetup setup = HandEyeSetup::kEyeToHand;
  geometry::Isometry3d X = geometry::Isometry3d::Identity();  ///< T_base_cam or T_gripper_cam (refined)
  geometry::Isometry3d Y = geometry::Isometry3d::Identity();  ///< T_gripper_board or T_base_board
  std::vector<MethodResult> methods;                          ///< PARK, TSAI, ANDREFF
  int pairs_used = 0;     ///< all pairs of the samples kept (what OpenCV's solvers use)
  int pairs_dropped = 0;  ///< samples dropped by the relative-rotation window
  std::vector<std::string> dropped_samples;
  double axxb_rot_rms_deg = 0, axxb_trans_rms_mm = 0;  ///< AX = XB over the pairs used
  std::vector<SampleResidual> samples;
  std::vector<std::string> suspects;  ///< excluded: the result is the solve without them
};

/// Solves from robot poses and board poses (same order). "" on success, else why there is no result:
/// fewer than 3 samples, count mismatch, non-finite input, all rotations about one axis, too few samples
/// once near-duplicate rotations are dropped, or no solution without the suspect samples.
std::string solve_handeye(HandEyeSetup setup, const std::vector<PoseSample>& robot,
                          const std::vector<geometry::Isometry3d>& T_cam_board, const std::vector<double>& reproj_rms,
                          const HandEyeOptions& opt, HandEyeResult* out);

double rotation_deg(const Eigen::Matrix3d& R);  ///< angle of a rotation, degrees

}  // namespace pointact::calibration
