#include "pointact/calibration/handeye.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "pointact/geometry/camera_model.h"

namespace pointact::calibration {
namespace {

using geometry::Isometry3d;
constexpr double kPi = 3.14159265358979323846;

Isometry3d exp_se3(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d w = xi.head<3>();
  const double a = w.norm();
  const Eigen::Matrix3d R = a > 1e-15 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
  return geometry::make_transform(R, xi.tail<3>());
}

Eigen::Matrix<double, 6, 1> log_se3(const Isometry3d& T) {
  const Eigen::AngleAxisd aa(T.rotation());
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = aa.angle() * aa.axis();
  r.tail<3>() = T.translation();
  return r;
}

cv::Mat cv_mat(const Eigen::Matrix3d& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.at<double>(i, j) = R(i, j);
  return m;
}
cv::Mat cv_vec(const Eigen::Vector3d& t) { return (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z()); }

bool finite(const Isometry3d& T) { return T.matrix().allFinite(); }

// Residual of one sample: Y⁻¹ · G · X · C should be the identity (rotation vector in rad, translation in m).
Eigen::Matrix<double, 6, 1> residual(const Isometry3d& X, const Isometry3d& Y, const Isometry3d& G,
                                     const Isometry3d& C) {
  return log_se3(Y.inverse() * G * X * C);
}

// Gauss-Newton/LM on X and Y over every sample, right-multiplied perturbations, numeric Jacobians.
void refine(const std::vector<Isometry3d>& G, const std::vector<Isometry3d>& C, Isometry3d* X, Isometry3d* Y) {
  const int n = static_cast<int>(G.size());
  auto cost = [&](const Isometry3d& x, const Isometry3d& y) {
    double c = 0;
    for (int i = 0; i < n; ++i) c += residual(x, y, G[i], C[i]).squaredNorm();
    return c;
  };
  double lambda = 1e-3, current = cost(*X, *Y);
  for (int it = 0; it < 50; ++it) {
    Eigen::MatrixXd J(6 * n, 12);
    Eigen::VectorXd r(6 * n);
    for (int i = 0; i < n; ++i) r.segment<6>(6 * i) = residual(*X, *Y, G[i], C[i]);
    const double h = 1e-7;
    for (int k = 0; k < 12; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d(k % 6) = h;
      const Isometry3d Xp = k < 6 ? Isometry3d(*X * exp_se3(d)) : *X;
      const Isometry3d Yp = k < 6 ? *Y : Isometry3d(*Y * exp_se3(d));
      for (int i = 0; i < n; ++i) J.block<6, 1>(6 * i, k) = (residual(Xp, Yp, G[i], C[i]) - r.segment<6>(6 * i)) / h;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      const Isometry3d Xn = *X * exp_se3(step.head<6>()), Yn = *Y * exp_se3(step.tail<6>());
      const double c = cost(Xn, Yn);
      if (c < current) {
        *X = Xn;
        *Y = Yn;
        improved = step.norm() > 1e-12;
        lambda = std::max(lambda / 10, 1e-9);
        if (current - c < 1e-18) improved = false;
        current = c;
        if (!improved) return;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) return;
  }
}

std::string fmt(const char* f, double a, double b = 0) {
  char s[160];
  std::snprintf(s, sizeof s, f, a, b);
  return s;
}

}  // namespace

double rotation_deg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / kPi; }

std::string parse_pose_csv(const std::string& text, const std::string& file, std::vector<PoseSample>* out) {
  std::istringstream in(text);
  std::string line;
  int no = 0;
  std::vector<PoseSample> samples;
  const char* header = "image,x_m,y_m,z_m,qx,qy,qz,qw";
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (samples.empty() && line.rfind("image,", 0) == 0) {
      if (line != header) return file + ":" + std::to_string(no) + ": header must be '" + header + "'";
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) f.push_back(item);
    if (f.size() != 8) {
      return file + ":" + std::to_string(no) + ": " + std::to_string(f.size()) + " fields, expected 8 (" + header + ")";
    }
    double v[7];
    for (int i = 0; i < 7; ++i) {
      std::size_t used = 0;
      try {
        v[i] = std::stod(f[i + 1], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != f[i + 1].size()) {
        return file + ":" + std::to_string(no) + ": field " + std::to_string(i + 2) + " '" + f[i + 1] +
               "' is not a number";
      }
      if (!std::isfinite(v[i])) {
        return file + ":" + std::to_string(no) + ": field " + std::to_string(i + 2) + " is " + f[i + 1] +
               " (every pose value must be finite)";
      }
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      return file + ":" + std::to_string(no) + ": quaternion norm " + fmt("%.6f", q.norm()) + " (must be 1 ± 0.001)";
    }
    PoseSample s;
    s.image = f[0];
    s.T_base_tcp = geometry::make_transform(q.normalized().toRotationMatrix(), Eigen::Vector3d(v[0], v[1], v[2]));
    samples.push_back(s);
  }
  *out = samples;
  return "";
}

std::string pose_csv(const std::vector<PoseSample>& samples) {
  std::ostringstream s;
  s.precision(17);
  s << "image,x_m,y_m,z_m,qx,qy,qz,qw\n";
  for (const auto& p : samples) {
    const Eigen::Quaterniond q(p.T_base_tcp.rotation());
    const Eigen::Vector3d t = p.T_base_tcp.translation();
    s << p.image << "," << t.x() << "," << t.y() << "," << t.z() << "," << q.x() << "," << q.y() << "," << q.z() << ","
      << q.w() << "\n";
  }
  return s.str();
}

bool estimate_board_pose(const BoardDetection& d, const geometry::Intrinsics& k, Isometry3d* T_cam_board,
                         double* rms_px) {
  if (!d.found || d.image_px.size() < 4) return false;
  // Corners to normalised coordinates through pointact's own camera model (any RealSense distortion),
  // then PnP with an identity camera: OpenCV has no inverse Brown-Conrady.
  std::vector<cv::Point2f> norm;
  for (const auto& p : d.image_px) {
    Eigen::Vector3d ray;
    if (geometry::deproject(k, Eigen::Vector2d(p.x, p.y), 1.0, &ray) != geometry::GeomStatus::kOk) return false;
    norm.emplace_back(static_cast<float>(ray.x()), static_cast<float>(ray.y()));
  }
  cv::Mat rvec, tvec;
  const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
  try {
    if (!cv::solvePnP(d.object_m, norm, I, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) return false;
    cv::solvePnPRefineLM(d.object_m, norm, I, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception&) {
    return false;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
  *T_cam_board =
      geometry::make_transform(Re, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  double sq = 0;
  for (std::size_t i = 0; i < d.object_m.size(); ++i) {
    const auto& o = d.object_m[i];
    Eigen::Vector2d uv;
    if (geometry::project(k, *T_cam_board * Eigen::Vector3d(o.x, o.y, o.z), &uv) != geometry::GeomStatus::kOk)
      return false;
    sq += (uv - Eigen::Vector2d(d.image_px[i].x, d.image_px[i].y)).squaredNorm();
  }
  if (rms_px != nullptr) *rms_px = std::sqrt(sq / static_cast<double>(d.object_m.size()));
  return finite(*T_cam_board);
}

namespace {

std::string solve_once(HandEyeSetup setup, const std::vector<PoseSample>& robot,
                       const std::vector<Isometry3d>& T_cam_board, const std::vector<int>& use,
                       const HandEyeOptions& opt, HandEyeResult* res) {
  // G X C = Y for every sample: eye-in-hand G = T_base_tcp, X = T_tcp_cam, Y = T_base_board; eye-to-hand
  // G = T_tcp_base, X = T_base_cam, Y = T_tcp_board.
  std::vector<Isometry3d> G, C;
  std::vector<int> kept;
  // OpenCV 4.6's solvers use every pair (i < j), so a sample is kept only if its rotation relative to
  // every sample kept so far is inside the window (a near-duplicate or near-half-turn pair carries no or
  // an ill-defined rotation axis, and PARK's log map is ambiguous near π).
  for (const int i : use) {
    const Isometry3d g =
        setup == HandEyeSetup::kEyeInHand ? robot[i].T_base_tcp : Isometry3d(robot[i].T_base_tcp.inverse());
    bool fits = true;
    for (const Isometry3d& k : G) {
      const double rot = rotation_deg((k.inverse() * g).rotation());
      fits &= rot >= opt.min_pair_rotation_deg && rot <= opt.max_pair_rotation_deg;
    }
    if (!fits) {
      res->dropped_samples.push_back(robot[i].image);
      continue;
    }
    G.push_back(g);
    C.push_back(T_cam_board[i]);
    kept.push_back(i);
  }
  res->pairs_dropped = static_cast<int>(res->dropped_samples.size());
  if (G.size() < 3) {
    return std::to_string(G.size()) + " samples left after dropping those within " +
           fmt("%.0f deg (or beyond %.0f deg) of another sample's rotation", opt.min_pair_rotation_deg,
               opt.max_pair_rotation_deg) +
           "; at least 3 needed";
  }
  // Degenerate: every motion about one axis leaves the translation along it unobservable.
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t i = 1; i < G.size(); ++i)
    axes.push_back(Eigen::AngleAxisd((G[i - 1].inverse() * G[i]).rotation()).axis());
  bool distinct = false;
  for (std::size_t i = 1; i < axes.size(); ++i) distinct |= axes[0].cross(axes[i]).norm() > std::sin(5.0 * kPi / 180.0);
  if (!distinct) {
    return "all robot rotations are about one axis (within 5 deg): the hand-eye translation along it is not "
           "determined; "
           "add poses rotated about other axes";
  }
  res->pairs_used = static_cast<int>(G.size() * (G.size() - 1) / 2);
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (std::size_t i = 0; i < G.size(); ++i) {
    Rg.push_back(cv_mat(G[i].rotation()));
    tg.push_back(cv_vec(G[i].translation()));
    Rc.push_back(cv_mat(C[i].rotation()));
    tc.push_back(cv_vec(C[i].translation()));
  }
  res->methods.clear();
  const std::pair<const char*, cv::HandEyeCalibrationMethod> methods[] = {
      {"PARK", cv::CALIB_HAND_EYE_PARK}, {"TSAI", cv::CALIB_HAND_EYE_TSAI}, {"ANDREFF", cv::CALIB_HAND_EYE_ANDREFF}};
  for (const auto& [name, m] : methods) {
    MethodResult mr;
    mr.name = name;
    try {
      cv::Mat R, t;
      cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, m);
      Eigen::Matrix3d Re;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
      mr.X = geometry::make_transform(Re, Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
      mr.ok = finite(mr.X) && geometry::is_rotation(Re, 1e-4);
    } catch (const cv::Exception&) {
      mr.ok = false;
    }
    res->methods.push_back(mr);
  }
  if (!res->methods[0].ok) return "PARK returned no valid rotation (inputs inconsistent?)";
  Isometry3d X = res->methods[0].X;
  Isometry3d Y = G[0] * X * C[0];
  refine(G, C, &X, &Y);
  res->X = X;
  res->Y = Y;
  for (auto& m : res->methods) {
    if (!m.ok) continue;
    m.rot_diff_deg = rotation_deg(m.X.rotation().transpose() * X.rotation());
    m.trans_diff_mm = 1e3 * (m.X.translation() - X.translation()).norm();
  }
  // AX = XB over every pair the solvers saw: A = G_j⁻¹ G_i, B = C_j C_i⁻¹ (from G_i X C_i = G_j X C_j).
  double sr = 0, st = 0;
  for (std::size_t j = 1; j < G.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      const Isometry3d A = G[j].inverse() * G[i], B = C[j] * C[i].inverse();
      const Isometry3d E = (A * X).inverse() * (X * B);
      sr += std::pow(rotation_deg(E.rotation()), 2);
      st += std::pow(1e3 * E.translation().norm(), 2);
    }
  }
  res->axxb_rot_rms_deg = std::sqrt(sr / res->pairs_used);
  res->axxb_trans_rms_mm = std::sqrt(st / res->pairs_used);
  return "";
}

}  // namespace

std::string solve_handeye(HandEyeSetup setup, const std::vector<PoseSample>& robot,
                          const std::vector<Isometry3d>& T_cam_board, const std::vector<double>& reproj_rms,
                          const HandEyeOptions& opt, HandEyeResult* out) {
  if (robot.size() != T_cam_board.size()) {
    return std::to_string(robot.size()) + " robot poses but " + std::to_string(T_cam_board.size()) + " board poses";
  }
  if (robot.size() < 3) return std::to_string(robot.size()) + " pose samples; hand-eye calibration needs at least 3";
  if (!reproj_rms.empty() && reproj_rms.size() != robot.size())
    return "reprojection errors and samples differ in count";
  for (std::size_t i = 0; i < robot.size(); ++i) {
    if (!finite(robot[i].T_base_tcp) || !finite(T_cam_board[i]))
      return "sample " + robot[i].image + ": non-finite pose";
  }
  HandEyeResult res;
  res.setup = setup;
  std::vector<int> all(robot.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  if (std::string e = solve_once(setup, robot, T_cam_board, all, opt, &res); !e.empty()) return e;
  // Per-sample scatter of the board pose implied by each sample around the joint estimate.
  auto scatter = [&](const HandEyeResult& r) {
    std::vector<SampleResidual> s;
    for (std::size_t i = 0; i < robot.size(); ++i) {
      const Isometry3d g =
          setup == HandEyeSetup::kEyeInHand ? robot[i].T_base_tcp : Isometry3d(robot[i].T_base_tcp.inverse());
      const Isometry3d d = r.Y.inverse() * g * r.X * T_cam_board[i];
      SampleResidual sr;
      sr.image = robot[i].image;
      sr.scatter_mm = 1e3 * d.translation().norm();
      sr.scatter_deg = rotation_deg(d.rotation());
      sr.reprojection_rms_px = i < reproj_rms.size() ? reproj_rms[i] : 0.0;
      s.push_back(sr);
    }
    return s;
  };
  res.samples = scatter(res);
  std::vector<double> mm;
  for (const auto& s : res.samples) mm.push_back(s.scatter_mm);
  std::nth_element(mm.begin(), mm.begin() + static_cast<std::ptrdiff_t>(mm.size() / 2), mm.end());
  const double limit = std::max(opt.suspect_scatter_factor * mm[mm.size() / 2], opt.suspect_scatter_floor_mm);
  std::vector<int> good;
  for (std::size_t i = 0; i < res.samples.size(); ++i) {
    if (res.samples[i].scatter_mm > limit) {
      res.samples[i].suspect = true;
      res.suspects.push_back(res.samples[i].image);
    } else {
      good.push_back(static_cast<int>(i));
    }
  }
  if (!res.suspects.empty() && good.size() >= 3) {
    // Solve again without the suspects; their scatter is reported against the clean estimate.
    HandEyeResult clean;
    clean.setup = setup;
    const std::string e = solve_once(setup, robot, T_cam_board, good, opt, &clean);
    if (!e.empty()) {
      std::string names;
      for (const auto& n : res.suspects) names += (names.empty() ? "" : ", ") + n;
      return "suspect samples (" + names + ") and without them no solution: " + e;
    }
    clean.suspects = res.suspects;
    clean.samples = scatter(clean);
    for (auto& s : clean.samples) {
      s.suspect = std::find(clean.suspects.begin(), clean.suspects.end(), s.image) != clean.suspects.end();
    }
    res = clean;
  } else if (!res.suspects.empty()) {
    return std::to_string(good.size()) + " samples left without the suspects; at least 3 needed";
  }
  *out = res;
  return "";
}

}  // namespace pointact::calibration
