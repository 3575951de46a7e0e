#include <poll.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "pointact/calibration/handeye.h"
#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/durable_file.h"
#include "pointact/core/triple_buffer.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/dds_camera/dds_camera_source.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/msgs/msgs.h"
#include "pointact/sensors/png_io.h"
#include "pointact/sensors/sensor_source.h"

namespace pointact::calibration {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

const char* kCaptureUsage =
    "Usage: pointact-calib capture --calib FILE --out DIR [--interval S | --key] [--count N] [--domain ID]\n"
    "                              [--profile loopback|robot|secure|default|FILE.xml] [--max-skew-ms MS]\n"
    "                              [--security DIR]\n"
    "  Subscribes to rt/pointact/robot_state and the realsense-ros colour / aligned-depth topics and saves\n"
    "  synchronised samples into DIR: pose_NNN.png (colour), depth_NNN.png (z16) and poses.csv (TCP in the\n"
    "  base frame, the format handeye reads). --key: Enter captures, q + Enter stops (default: every\n"
    "  --interval seconds, 2). A sample whose robot state is more than --max-skew-ms (default 30) from the\n"
    "  colour frame's stamp is skipped: hold the robot still while capturing. --security DIR: DDS Security\n"
    "  with the files of pointact-security in DIR, as role 'calibration' (then only the arm's robot_state\n"
    "  and the camera's frames are accepted); needed with --profile secure.\n";

bool stdin_line(std::string* line) {
  pollfd p{0, POLLIN, 0};
  if (poll(&p, 1, 100) <= 0) return false;
  char buf[256];
  const ssize_t n = read(0, buf, sizeof buf - 1);
  if (n <= 0) return false;
  buf[n] = '\0';
  *line = buf;
  return true;
}

}  // namespace

int cmd_capture(int argc, char** argv) {
  std::string calib_path, out_dir, profile = "robot", security_dir;
  double interval_s = 2.0, max_skew_ms = 30.0;
  int count = 20, domain = 0;
  bool key = false;
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      std::fputs(kCaptureUsage, stdout);
      return 0;
    }
    if (k == "--key") {
      key = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "pointact-calib capture: %s needs a value\n", k.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (k == "--calib") {
      calib_path = v;
    } else if (k == "--out") {
      out_dir = v;
    } else if (k == "--interval") {
      interval_s = core::number_arg("pointact-calib capture", "--interval", v, 0.0, 3600.0);
    } else if (k == "--count") {
      count = static_cast<int>(core::int_arg("pointact-calib capture", "--count", v, 1, 100000));
    } else if (k == "--domain") {
      domain = static_cast<int>(core::int_arg("pointact-calib capture", "--domain", v, 0, 232));
    } else if (k == "--profile") {
      profile = v;
    } else if (k == "--security") {
      security_dir = v;
    } else if (k == "--max-skew-ms") {
      max_skew_ms = core::number_arg("pointact-calib capture", "--max-skew-ms", v, 0.0, 10000.0);
    } else {
      std::fprintf(stderr, "pointact-calib capture: unknown option '%s'\n%s", k.c_str(), kCaptureUsage);
      return 2;
    }
  }
  if (calib_path.empty() || out_dir.empty() || !(interval_s > 0) || count < 1 || !(max_skew_ms > 0)) {
    std::fprintf(stderr, "pointact-calib capture: --calib and --out are required; interval, count and skew positive\n");
    return 2;
  }
  geometry::Calibration c;
  if (const Status e = geometry::load_calibration(calib_path, &c); !e.is_ok()) {
    std::fprintf(stderr, "pointact-calib: %s\n", e.message());
    return 1;
  }
  std::filesystem::create_directories(out_dir);
  if (std::filesystem::exists(out_dir + "/poses.csv")) {
    // poses.csv is appended sample by sample; another session's rows must never mix into it.
    std::fprintf(stderr, "pointact-calib capture: %s/poses.csv exists: capture into a new folder, or remove it\n",
                 out_dir.c_str());
    return 1;
  }
  dds::Participant participant;
  dds::Reader<msgs::RobotState> state_rd;
  dds::DdsSettings dds_settings;
  dds_settings.domain_id = domain;
  dds_settings.profile = profile;
  dds_settings.security = {security_dir, security_dir.empty() ? "" : "calibration"};
  Status st = participant.create(dds_settings);
  if (st.is_ok()) st = state_rd.create(participant.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-calib capture: %s\n", st.message());
    return 1;
  }
  const int W = c.color.width, H = c.color.height;
  sensors::DepthHistory depth(8, W, H);
  core::TripleBuffer<sensors::ColorFrame> color;
  for (int i = 0; i < 3; ++i) color.slot(i).rgb.assign(static_cast<std::size_t>(W) * H * 3, 0);
  std::unique_ptr<sensors::SensorSource> source;
  st = dds_camera::make_dds_camera_source(dds_camera::DdsCameraSettings(), static_cast<int>(participant.handle()),
                                          c.color, &source);
  if (st.is_ok()) st = source->start({&depth, &color});
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-calib capture: %s\n", st.message());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  char every[48];
  std::snprintf(every, sizeof every, "every %.3g s", interval_s);
  std::printf("capture: %s, %dx%d; %s; saving up to %d samples into %s\n", source->describe().c_str(), W, H,
              key ? "Enter captures, q + Enter stops" : every, count, out_dir.c_str());
  std::vector<PoseSample> samples;
  msgs::RobotState state{};
  bool have_state = false;
  std::vector<std::uint16_t> depth_buf(static_cast<std::size_t>(W) * H);
  auto next = std::chrono::steady_clock::now() + std::chrono::duration<double>(interval_s);
  while (!g_stop.load() && static_cast<int>(samples.size()) < count) {
    bool trigger = false;
    if (key) {
      std::string line;
      if (stdin_line(&line)) {
        if (!line.empty() && line[0] == 'q') break;
        trigger = true;
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (std::chrono::steady_clock::now() >= next) {
        trigger = true;
        next += std::chrono::duration<double>(interval_s);
      }
    }
    while (state_rd.take(&state)) have_state = true;
    if (!trigger) continue;
    const bool have_color = color.update() || color.front().stamp_ns != 0;
    const sensors::ColorFrame& f = color.front();
    std::int64_t depth_stamp = 0;
    if (!have_state || !have_color || f.stamp_ns == 0) {
      std::printf("  waiting: %s%s (camera: %s)\n", have_state ? "" : "no robot state yet ",
                  have_color ? "" : "no colour frame yet",
                  source->last_problem().empty() ? "ok" : source->last_problem().c_str());
      continue;
    }
    const double skew_ms = std::abs(static_cast<double>(state.stamp_ns - f.stamp_ns)) / 1e6;
    if (skew_ms > max_skew_ms) {
      std::printf(
          "  skipped: robot state %.0f ms from the colour frame (> %.0f ms; is the robot still, clocks synced?)\n",
          skew_ms, max_skew_ms);
      continue;
    }
    const bool have_depth = depth.copy_nearest(f.stamp_ns, 20'000'000, depth_buf.data(), &depth_stamp);
    const double p[3] = {state.tcp_position_m[0], state.tcp_position_m[1], state.tcp_position_m[2]};
    const Eigen::Vector3d rv(state.tcp_rotvec_rad[0], state.tcp_rotvec_rad[1], state.tcp_rotvec_rad[2]);
    if (!std::isfinite(p[0] + p[1] + p[2]) || !rv.allFinite()) {
      std::printf("  skipped: the robot state holds a non-finite pose\n");
      continue;
    }
    const double a = rv.norm();
    const Eigen::Matrix3d R = a > 1e-12 ? Eigen::AngleAxisd(a, rv / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
    char name[32];
    std::snprintf(name, sizeof name, "pose_%03zu.png", samples.size());
    const std::string base = out_dir + "/";
    if (const Status e = sensors::write_png_rgb8(base + name, W, H, f.rgb.data()); !e.is_ok()) {
      std::fprintf(stderr, "pointact-calib capture: %s\n", e.message());
      return 1;
    }
    if (have_depth) {
      char dname[32];
      std::snprintf(dname, sizeof dname, "depth_%03zu.png", samples.size());
      if (const Status e = sensors::write_png_z16(base + dname, W, H, depth_buf.data()); !e.is_ok()) {
        std::fprintf(stderr, "pointact-calib capture: %s\n", e.message());
        return 1;
      }
    }
    PoseSample s;
    s.image = name;
    s.T_base_tcp = geometry::make_transform(R, Eigen::Vector3d(p[0], p[1], p[2]));
    samples.push_back(s);
    // Appended and synced per sample: an interrupted session keeps every sample captured so far.
    std::string row = pose_csv({s});
    if (samples.size() > 1) row = row.substr(row.find('\n') + 1);  // the header once, with the first row
    row.pop_back();                                                // append_line_durably adds the newline
    if (const Status e = core::append_line_durably(base + "poses.csv", row); !e.is_ok()) {
      std::fprintf(stderr, "pointact-calib capture: %s\n", e.message());
      return 1;
    }
    std::printf("  captured %zu/%d: %s, skew %.1f ms%s\n", samples.size(), count, name, skew_ms,
                have_depth ? "" : " (no depth frame within 20 ms: colour only)");
    std::fflush(stdout);
  }
  source->stop();
  std::printf("capture: %zu samples in %s/poses.csv\n", samples.size(), out_dir.c_str());
  return samples.empty() ? 1 : 0;
}

}  // namespace pointact::calibration
