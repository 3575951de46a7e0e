// pointact-calib's library against rendered ground truth: the board frame convention, intrinsics, both
// hand-eye setups with and without noise, a corrupted sample, degenerate inputs, the depth check and the
// camera_info round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <random>

#include "pointact/calibration/board.h"
#include "pointact/calibration/board_render.h"
#include "pointact/calibration/depth_check.h"
#include "pointact/calibration/handeye.h"
#include "pointact/calibration/intrinsics_calib.h"
#include "pointact/calibration/synthetic.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/camera_model.h"

namespace pointact::calibration {
namespace {

BoardSpec board(const char* s) {
  BoardSpec b;
  EXPECT_EQ(parse_board(s, &b), "");
  return b;
}

geometry::Intrinsics d435(bool distorted) {
  return distorted ? geometry::d435_color_640x480(geometry::DistortionModel::kBrownConrady,
                                                  {0.08, -0.15, 0.0005, -0.0004, 0.05})
                   : geometry::d435_color_640x480();
}

double rot_err_deg(const geometry::Isometry3d& a, const geometry::Isometry3d& b) {
  return rotation_deg(a.rotation().transpose() * b.rotation());
}
double trans_err_mm(const geometry::Isometry3d& a, const geometry::Isometry3d& b) {
  return 1e3 * (a.translation() - b.translation()).norm();
}

TEST(Board, ObjectPointsFollowOpenCv46TopLeftConvention) {
  // The ids → object points mapping equals OpenCV 4.6's own ChArUco board (origin top-left, +y down).
  const BoardSpec b = board("charuco:8x6:0.03:0.022:DICT_4X4_50");
  auto cv_board =
      cv::aruco::CharucoBoard::create(8, 6, 0.03f, 0.022f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  ASSERT_EQ(static_cast<int>(cv_board->chessboardCorners.size()), b.corners());
  for (int id = 0; id < b.corners(); ++id) {
    const cv::Point3f mine = corner_object_point(b, id), theirs = cv_board->chessboardCorners[id];
    EXPECT_NEAR(mine.x, theirs.x, 1e-6) << id;
    EXPECT_NEAR(mine.y, theirs.y, 1e-6) << id;
    EXPECT_EQ(theirs.z, 0.0f);
  }
  // Seen upright (board +x = image right, +y = image down), id 0 is the top-left corner, ids run to the
  // right along a row, and the next row lies below.
  const geometry::Intrinsics k = d435(false);
  const RayTable rays = make_ray_table(k, 3);
  const BoardRenderer r = make_board_renderer(b);
  const geometry::Isometry3d T =
      geometry::make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-b.width_m() / 2, -b.height_m() / 2, 0.5));
  const BoardDetection d = detect_board(b, render_board(r, rays, T));
  ASSERT_TRUE(d.found) << d.problem;
  cv::Point2f p0, p1, p7;
  int found = 0;
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    if (d.ids[i] == 0) p0 = d.image_px[i], ++found;
    if (d.ids[i] == 1) p1 = d.image_px[i], ++found;
    if (d.ids[i] == 7) p7 = d.image_px[i], ++found;
  }
  ASSERT_EQ(found, 3) << "corners 0, 1 and 7 must all be detected in this upright view";
  EXPECT_LT(p0.x, k.ppx);
  EXPECT_LT(p0.y, k.ppy);
  EXPECT_GT(p1.x, p0.x + 20);
  EXPECT_NEAR(p1.y, p0.y, 1.0);
  EXPECT_GT(p7.y, p0.y + 20);
  EXPECT_NEAR(p7.x, p0.x, 1.0);
  // The estimated board frame has the same axes (a fronto-parallel view is PnP's weakest case, hence
  // the loose bounds; the axes are what this test pins).
  geometry::Isometry3d est;
  ASSERT_TRUE(estimate_board_pose(d, k, &est, nullptr));
  EXPECT_LT(trans_err_mm(est, T), 3.0);
  EXPECT_GT(est.rotation().col(0).dot(Eigen::Vector3d::UnitX()), 0.999);
  EXPECT_GT(est.rotation().col(1).dot(Eigen::Vector3d::UnitY()), 0.999);
}

TEST(Board, SpecsAreParsedStrictly) {
  BoardSpec b;
  EXPECT_EQ(parse_board("chessboard:9x7:0.025", &b), "");
  EXPECT_EQ(b.corners(), 48);
  EXPECT_NE(parse_board("chessboard:9x7", &b).find("expected"), std::string::npos);
  EXPECT_NE(parse_board("charuco:8x6:0.03:0.04", &b).find("smaller"), std::string::npos);
  EXPECT_NE(parse_board("charuco:8x6:0.03:0.022:DICT_9X9", &b).find("unknown dictionary"), std::string::npos);
  EXPECT_NE(parse_board("circles:4x11:0.02", &b).find("starts with"), std::string::npos);
  EXPECT_NE(parse_board("chessboard:2x7:0.02", &b).find("at least 3"), std::string::npos);
}

TEST(Board, AnImageWithoutABoardIsNotADetection) {
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  for (const char* s : {"chessboard:9x7:0.025", "charuco:8x6:0.03:0.022"}) {
    const BoardDetection d = detect_board(board(s), blank);
    EXPECT_FALSE(d.found) << s;
    EXPECT_FALSE(d.problem.empty());
  }
}

TEST(Intrinsics, NoiseFreeRenderingsGiveTheTruth) {
  const BoardSpec b = board("chessboard:9x7:0.025");
  const geometry::Intrinsics truth = d435(true);
  const RayTable rays = make_ray_table(truth, 3);
  const BoardRenderer r = make_board_renderer(b);
  std::vector<BoardDetection> det;
  std::vector<std::string> names;
  for (const auto& T : intrinsics_view_poses(b, truth, 15, 1)) {
    det.push_back(detect_board(b, render_board(r, rays, T)));
    names.push_back("view" + std::to_string(names.size()));
  }
  IntrinsicsResult res;
  ASSERT_EQ(calibrate_intrinsics(b, det, names, {640, 480}, &res), "");
  EXPECT_GE(res.views_used, 10);
  EXPECT_LT(res.rms_px, 0.1);
  EXPECT_LT(std::abs(res.intrinsics.fx / truth.fx - 1), 0.005);
  EXPECT_LT(std::abs(res.intrinsics.fy / truth.fy - 1), 0.005);
  EXPECT_LT(std::abs(res.intrinsics.ppx / truth.ppx - 1), 0.005);
  EXPECT_LT(std::abs(res.intrinsics.ppy / truth.ppy - 1), 0.005);
  EXPECT_EQ(res.intrinsics.model, geometry::DistortionModel::kBrownConrady);
  EXPECT_GT(res.std_fx, 0.0);
  // The distortion is recovered too (the renderer's Brown-Conrady coefficients).
  EXPECT_NEAR(res.intrinsics.coeffs[0], truth.coeffs[0], 0.01);
  EXPECT_NEAR(res.intrinsics.coeffs[1], truth.coeffs[1], 0.03);
  EXPECT_NEAR(res.intrinsics.coeffs[2], truth.coeffs[2], 0.001);
  EXPECT_NEAR(res.intrinsics.coeffs[3], truth.coeffs[3], 0.001);
  // Views without a full chessboard are reported with a reason, and the count adds up.
  int used = 0;
  for (const auto& v : res.views) used += v.used ? 1 : 0;
  EXPECT_EQ(used, res.views_used);
  EXPECT_LT(res.views_used, static_cast<int>(res.views.size())) << "the dataset has partial views to reject";
  for (const auto& v : res.views) {
    if (!v.used) {
      EXPECT_TRUE(v.rejected_because.find("no board") != std::string::npos ||
                  v.rejected_because.find("reprojection RMS") != std::string::npos)
          << v.name << ": " << v.rejected_because;
    }
  }
}

TEST(Board, DetectedCornersLandOnTheProjectedTruth) {
  // Pixel-centre conventions of the renderer, the detector and the camera model agree: detected corners
  // sit on geometry::project(T · corner) to a small fraction of a pixel (a half-pixel slip fails this).
  const geometry::Intrinsics k = d435(true);
  const RayTable rays = make_ray_table(k, 3);
  for (const char* spec : {"chessboard:9x7:0.025", "charuco:8x6:0.03:0.022"}) {
    const BoardSpec b = board(spec);
    const BoardRenderer r = make_board_renderer(b);
    double sum = 0, n = 0;
    Eigen::Vector2d bias(0, 0);
    for (const auto& T : intrinsics_view_poses(b, k, 8, 1)) {
      const BoardDetection d = detect_board(b, render_board(r, rays, T));
      if (!d.found) continue;
      for (std::size_t i = 0; i < d.ids.size(); ++i) {
        Eigen::Vector2d uv;
        const auto& o = d.object_m[i];
        ASSERT_EQ(geometry::project(k, T * Eigen::Vector3d(o.x, o.y, o.z), &uv), geometry::GeomStatus::kOk);
        const Eigen::Vector2d e = Eigen::Vector2d(d.image_px[i].x, d.image_px[i].y) - uv;
        sum += e.norm();
        bias += e;
        n += 1;
      }
    }
    ASSERT_GT(n, 100) << spec;
    EXPECT_LT(sum / n, 0.25) << spec << ": mean corner error, px";
    EXPECT_LT((bias / n).norm(), 0.05) << spec << ": mean corner offset, px";
  }
}

TEST(Intrinsics, TooFewUsableViewsIsAnErrorNotAResult) {
  const BoardSpec b = board("chessboard:9x7:0.025");
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  std::vector<BoardDetection> det(4, detect_board(b, blank));
  IntrinsicsResult res;
  const std::string e = calibrate_intrinsics(b, det, {"a", "b", "c", "d"}, {640, 480}, &res);
  EXPECT_NE(e.find("0 usable views of 4"), std::string::npos) << e;
}

struct HandEyeRun {
  HandEyeTruth truth;
  HandEyeResult result;
  std::string error;
};

// Renders the dataset, detects, adds corner noise, estimates the board poses and solves.
HandEyeRun run_handeye(HandEyeSetup setup, int count, double corner_noise_px, double noise_mm, double noise_deg,
                       unsigned seed, int corrupt = -1) {
  const BoardSpec b = board("charuco:8x6:0.03:0.022");
  const geometry::Intrinsics k = d435(false);
  static const RayTable rays = make_ray_table(k, 3);
  const BoardRenderer r = make_board_renderer(b);
  HandEyeRun run;
  run.truth = make_handeye_dataset(setup, b, count, noise_mm, noise_deg, seed);
  if (corrupt >= 0) {
    // A sample whose logged pose is 2 cm off (a stale robot state, say).
    auto& T = run.truth.robot[corrupt].T_base_tcp;
    T.translation() += Eigen::Vector3d(0.02, 0.0, -0.01);
  }
  std::mt19937 rng(seed + 100);
  std::normal_distribution<float> n(0.0f, static_cast<float>(corner_noise_px));
  std::vector<geometry::Isometry3d> poses;
  std::vector<double> rms;
  for (int i = 0; i < count; ++i) {
    BoardDetection d = detect_board(b, render_board(r, rays, run.truth.T_cam_board[i]));
    EXPECT_TRUE(d.found) << i << ": " << d.problem;
    if (corner_noise_px > 0) {
      for (auto& p : d.image_px) p += cv::Point2f(n(rng), n(rng));
    }
    geometry::Isometry3d T;
    double e = 0;
    EXPECT_TRUE(estimate_board_pose(d, k, &T, &e));
    poses.push_back(T);
    rms.push_back(e);
  }
  run.error = solve_handeye(setup, run.truth.robot, poses, rms, HandEyeOptions(), &run.result);
  return run;
}

TEST(HandEye, NoiseFreeBothSetupsWithin1mmAnd0p1Degree) {
  for (const HandEyeSetup s : {HandEyeSetup::kEyeToHand, HandEyeSetup::kEyeInHand}) {
    const HandEyeRun run = run_handeye(s, 15, 0.0, 0.0, 0.0, 3);
    ASSERT_EQ(run.error, "");
    EXPECT_LT(trans_err_mm(run.result.X, run.truth.X), 1.0);
    EXPECT_LT(rot_err_deg(run.result.X, run.truth.X), 0.1);
    EXPECT_TRUE(run.result.suspects.empty());
    ASSERT_EQ(run.result.methods.size(), 3u);
    EXPECT_EQ(run.result.methods[0].name, "PARK");
    EXPECT_TRUE(run.result.methods[0].ok);
  }
}

TEST(HandEye, RealisticNoiseWithin3mmAnd0p3DegreeAndACorruptedSampleIsFlagged) {
  for (const HandEyeSetup s : {HandEyeSetup::kEyeToHand, HandEyeSetup::kEyeInHand}) {
    const HandEyeRun clean = run_handeye(s, 15, 0.3, 0.5, 0.05, 5);
    ASSERT_EQ(clean.error, "");
    EXPECT_LT(trans_err_mm(clean.result.X, clean.truth.X), 3.0);
    EXPECT_LT(rot_err_deg(clean.result.X, clean.truth.X), 0.3);
    const HandEyeRun bad = run_handeye(s, 15, 0.3, 0.5, 0.05, 5, /*corrupt=*/6);
    ASSERT_EQ(bad.error, "");
    ASSERT_EQ(bad.result.suspects.size(), 1u);
    EXPECT_EQ(bad.result.suspects[0], "pose_006.png");
    EXPECT_TRUE(bad.result.samples[6].suspect);
    // Excluded from the final solve: the estimate stays within the noise bounds.
    EXPECT_LT(trans_err_mm(bad.result.X, bad.truth.X), 3.0);
    EXPECT_LT(rot_err_deg(bad.result.X, bad.truth.X), 0.3);
  }
}

TEST(HandEye, DegenerateInputsGiveSpecificErrors) {
  const HandEyeTruth t = make_handeye_dataset(HandEyeSetup::kEyeToHand, board("charuco:8x6:0.03:0.022"), 6, 0, 0, 9);
  HandEyeResult r;
  std::vector<PoseSample> two(t.robot.begin(), t.robot.begin() + 2);
  std::vector<geometry::Isometry3d> two_b(t.T_cam_board.begin(), t.T_cam_board.begin() + 2);
  EXPECT_NE(solve_handeye(HandEyeSetup::kEyeToHand, two, two_b, {}, {}, &r).find("at least 3"), std::string::npos);
  std::vector<geometry::Isometry3d> fewer(t.T_cam_board.begin(), t.T_cam_board.begin() + 5);
  EXPECT_NE(solve_handeye(HandEyeSetup::kEyeToHand, t.robot, fewer, {}, {}, &r).find("6 robot poses but 5 board poses"),
            std::string::npos);
  // All rotations about one axis (the base z axis through the TCP): the classic planar-motion trap.
  std::vector<PoseSample> planar;
  std::vector<geometry::Isometry3d> planar_b;
  for (int i = 0; i < 6; ++i) {
    PoseSample p;
    p.image = std::to_string(i).insert(0, 1, 'p');  // not "p" + …: GCC 12 -O3 false -Werror=restrict
    p.T_base_tcp = geometry::make_transform(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                            Eigen::Vector3d(0.5, 0.1 * i, 0.3));
    planar.push_back(p);
    planar_b.push_back((t.X.inverse() * p.T_base_tcp * t.Y));
  }
  EXPECT_NE(solve_handeye(HandEyeSetup::kEyeToHand, planar, planar_b, {}, {}, &r).find("about one axis"),
            std::string::npos);
  // Near-duplicate rotations (also between non-neighbouring samples) are dropped before the solvers,
  // which use every pair: six copies of two poses leave two samples, too few.
  std::vector<PoseSample> dup;
  std::vector<geometry::Isometry3d> dup_b;
  for (int i = 0; i < 6; ++i) {
    dup.push_back(t.robot[i % 2]);
    dup_b.push_back(t.T_cam_board[i % 2]);
  }
  const std::string de = solve_handeye(HandEyeSetup::kEyeToHand, dup, dup_b, {}, {}, &r);
  EXPECT_NE(de.find("2 samples left"), std::string::npos) << de;
  auto nan_b = t.T_cam_board;
  nan_b[2].translation().x() = std::nan("");
  EXPECT_NE(solve_handeye(HandEyeSetup::kEyeToHand, t.robot, nan_b, {}, {}, &r).find("non-finite"), std::string::npos);
}

TEST(HandEye, PoseFilesAreParsedStrictlyAndRoundTrip) {
  const HandEyeTruth t = make_handeye_dataset(HandEyeSetup::kEyeInHand, board("charuco:8x6:0.03:0.022"), 4, 0, 0, 2);
  std::vector<PoseSample> back;
  ASSERT_EQ(parse_pose_csv(pose_csv(t.robot), "p.csv", &back), "");
  ASSERT_EQ(back.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(trans_err_mm(back[i].T_base_tcp, t.robot[i].T_base_tcp), 1e-9);
    EXPECT_LT(rot_err_deg(back[i].T_base_tcp, t.robot[i].T_base_tcp), 1e-7);
  }
  const std::string h = "image,x_m,y_m,z_m,qx,qy,qz,qw\n";
  std::vector<PoseSample> out;
  EXPECT_NE(parse_pose_csv(h + "a.png,0.1,nan,0.3,0,0,0,1\n", "p.csv", &out).find("p.csv:2: field 3 is nan"),
            std::string::npos);
  EXPECT_NE(parse_pose_csv(h + "a.png,0.1,0.2,0.3,0,0,0,2\n", "p.csv", &out).find("quaternion norm"),
            std::string::npos);
  EXPECT_NE(parse_pose_csv(h + "a.png,0.1,0.2,0.3,0,0,1\n", "p.csv", &out).find("7 fields"), std::string::npos);
  EXPECT_NE(parse_pose_csv("image,x,y,z,qx,qy,qz,qw\n", "p.csv", &out).find("header must be"), std::string::npos);
  EXPECT_NE(parse_pose_csv(h + "a.png,0.1,0.2,abc,0,0,0,1\n", "p.csv", &out).find("not a number"), std::string::npos);
}

// Aligned depth of the board plane (z16, mm), optionally with a scale error.
cv::Mat plane_depth(const geometry::Intrinsics& k, const geometry::Isometry3d& T_cam_board, double scale) {
  cv::Mat d(k.height, k.width, CV_16UC1, cv::Scalar(0));
  const Eigen::Vector3d n = T_cam_board.rotation().col(2), p = T_cam_board.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      Eigen::Vector3d ray;
      if (geometry::deproject(k, Eigen::Vector2d(u, v), 1.0, &ray) != geometry::GeomStatus::kOk) continue;
      const double z = n.dot(p) / n.dot(ray);
      if (z > 0) d.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(1000.0 * z * scale));
    }
  }
  return d;
}

TEST(DepthCheck, ReportsBiasScaleAndFillAgainstTheBoardPlane) {
  const BoardSpec b = board("charuco:8x6:0.03:0.022");
  geometry::Calibration c;
  c.color = d435(false);
  const geometry::Isometry3d T =
      geometry::make_transform(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix(),
                               Eigen::Vector3d(-0.1, -0.08, 0.6));
  DepthCheckResult good, scaled;
  ASSERT_EQ(depth_check(c, plane_depth(c.color, T, 1.0), &b, &T, &good), "");
  EXPECT_NEAR(good.bias_mm, 0.0, 0.5);
  EXPECT_NEAR(good.scale_ratio, 1.0, 0.002);
  EXPECT_LT(good.plane_rms_mm, 0.5);
  EXPECT_GT(good.fill_rate, 0.99);
  ASSERT_EQ(depth_check(c, plane_depth(c.color, T, 1.02), &b, &T, &scaled), "");
  EXPECT_NEAR(scaled.scale_ratio, 1.02, 0.003);
  EXPECT_GT(scaled.bias_mm, 5.0);
  // Holes lower the fill rate; an all-zero frame is an error, not a plane.
  cv::Mat holes = plane_depth(c.color, T, 1.0);
  for (int v = 0; v < holes.rows; v += 2) holes.row(v).setTo(0);
  DepthCheckResult h;
  ASSERT_EQ(depth_check(c, holes, &b, &T, &h), "");
  EXPECT_NEAR(h.fill_rate, 0.5, 0.05);
  EXPECT_NE(depth_check(c, cv::Mat(480, 640, CV_16UC1, cv::Scalar(0)), nullptr, nullptr, &h).find("valid depth"),
            std::string::npos);
  EXPECT_NE(depth_check(c, cv::Mat(240, 320, CV_16UC1, cv::Scalar(500)), nullptr, nullptr, &h).find("aligned"),
            std::string::npos);
}

TEST(CameraInfo, RoundTripIsLossless) {
  const geometry::Intrinsics k = d435(true);
  geometry::Intrinsics back;
  std::string name;
  ASSERT_EQ(parse_camera_info(camera_info_yaml(k, "d435_front"), "ci.yaml", &back, &name), "");
  EXPECT_EQ(name, "d435_front");
  EXPECT_EQ(back.width, k.width);
  EXPECT_EQ(back.fx, k.fx);
  EXPECT_EQ(back.ppy, k.ppy);
  EXPECT_EQ(back.model, k.model);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(back.coeffs[i], k.coeffs[i]);
  EXPECT_NE(
      parse_camera_info("image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 0, 0]}\n",
                        "x.yaml", &back, &name)
          .find("9 numbers"),
      std::string::npos);
  // A non-finite or out-of-image value never reaches a calibration file.
  std::string inf_fx = camera_info_yaml(k, "x");
  const std::size_t at = inf_fx.find("data: [");
  inf_fx.replace(at, inf_fx.find(',', at) - at, "data: [.inf");
  EXPECT_NE(parse_camera_info(inf_fx, "x.yaml", &back, &name).find("finite"), std::string::npos);
  geometry::Intrinsics off = k;
  off.ppx = 900;
  EXPECT_NE(parse_camera_info(camera_info_yaml(off, "x"), "x.yaml", &back, &name).find("rejected"), std::string::npos);
  EXPECT_NE(
      parse_camera_info(camera_info_yaml(k, "x").replace(camera_info_yaml(k, "x").find("plumb_bob"), 9, "equidistant"),
                        "x.yaml", &back, &name)
          .find("equidistant"),
      std::string::npos);
}

}  // namespace
}  // namespace pointact::calibration
