// pointact-arm: the arm-side process. Consumes pointactd's action chunks over DDS and publishes a
// setpoint stream at the arm's rate (geometry_msgs/PoseStamped target + std_msgs/Float64 gripper width,
// for a Cartesian impedance controller such as franka_ros2's), with the executor's latency compensation,
// blending, limits and watchdog. SIGINT/SIGTERM decelerate to a hold, then exit with a summary.
#include <dds/version.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "pointact/arm/arm_config.h"
#include "pointact/arm/arm_loop.h"
#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/core/json_writer.h"
#include "pointact/core/service_cli.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"

namespace {

using namespace pointact;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "Usage: pointact-arm --config FILE [OPTION]...\n"
               "Executes pointactd's action chunks as a setpoint stream for the arm (pointact).\n"
               "\n"
               "  --config FILE      executor, safety envelope, DDS and output topics (see pointact-arm.yaml)\n"
               "  --check            validate the config, print a summary, exit 0 if usable, 1 if not\n"
               "  --dds-domain N     override dds.domain\n"
               "  --duration-s S     stop (decelerating to a hold) after S seconds (default: until a signal)\n"
               "  --stats-json FILE  on exit, write the jitter, latency and executor counters as JSON\n"
               "  --version          print version and architecture\n"
               "  --help             show this help\n"
               "\n"
               "Subscribes rt/pointact/action_chunk and rt/pointact/robot_state (the measured pose to hold\n"
               "before the first chunk); publishes the target pose and gripper width. Exit status: 0 success,\n"
               "1 a start-up check failed, 2 usage error.\n");
}

struct Io {
  dds::Reader<msgs::RobotState> state_rd;
  dds::Writer<msgs::RosPoseStamped> pose_wr;
  dds::Writer<msgs::RosFloat64> gripper_wr;
  msgs::RobotState state{};
  msgs::RosPoseStamped pose{};
  msgs::RosFloat64 gripper{};
  char frame_id[64] = {};
};

bool measure(void* ctx, arm::MeasuredPose* out) {
  Io& io = *static_cast<Io*>(ctx);
  if (!io.state_rd.take(&io.state)) return false;
  for (int i = 0; i < 3; ++i) {
    out->p_base_m[i] = io.state.tcp_position_m[i];
    out->rotvec_rad[i] = io.state.tcp_rotvec_rad[i];
  }
  out->gripper_width_m = io.state.finger_width_m[0] + io.state.finger_width_m[1];
  return true;
}

void sink(void* ctx, const arm::Setpoint& sp) {
  Io& io = *static_cast<Io*>(ctx);
  io.pose.header.stamp.sec = static_cast<std::int32_t>(sp.wall_ns / 1'000'000'000);
  io.pose.header.stamp.nanosec = static_cast<std::uint32_t>(sp.wall_ns % 1'000'000'000);
  io.pose.header.frame_id = io.frame_id;
  io.pose.pose.position.x = sp.p_base_m[0];
  io.pose.pose.position.y = sp.p_base_m[1];
  io.pose.pose.position.z = sp.p_base_m[2];
  io.pose.pose.orientation.x = sp.q_base_xyzw[0];
  io.pose.pose.orientation.y = sp.q_base_xyzw[1];
  io.pose.pose.orientation.z = sp.q_base_xyzw[2];
  io.pose.pose.orientation.w = sp.q_base_xyzw[3];
  io.gripper.data = sp.gripper_width_m;
  (void)io.pose_wr.write(io.pose);  // best effort at the arm's rate: the next setpoint follows
  (void)io.gripper_wr.write(io.gripper);
}

void log_line(void*, const char* line) {
  std::fprintf(stderr, "pointact-arm: %s\n", line);
  std::fflush(stderr);
}

std::string summary_json(const arm::ArmLoop& loop, const arm::ArmConfig& cfg) {
  const arm::JitterSummary j = arm::summarize_periods(loop.stats());
  const arm::ExecutorStats& s = loop.executor().stats();
  const core::LatencyStats& lat = loop.stats().chunk_to_setpoint;
  core::JsonWriter w;
  w.begin_object();
  w.num("rate_hz", cfg.executor.rate_hz);
  w.begin_object("period_us")
      .num("target", 1e6 / cfg.executor.rate_hz)
      .num("p50", j.p50_us)
      .num("p99", j.p99_us)
      .num("max", j.max_us)
      .integer("count", static_cast<long long>(j.count))
      .end_object();
  w.begin_object("chunk_to_first_setpoint_us")
      .num("p50", static_cast<double>(lat.percentile(50)) / 1e3)
      .num("p99", static_cast<double>(lat.percentile(99)) / 1e3)
      .integer("count", lat.count())
      .end_object();
  w.integer("chunks_received", static_cast<long long>(s.chunks_received));
  w.integer("motion_accepted", static_cast<long long>(s.motion_accepted));
  w.integer("holds_accepted", static_cast<long long>(s.holds_accepted));
  w.integer("refused", static_cast<long long>(s.refused));
  w.begin_object("refused_by");
  for (int e = 0; e < 16; ++e) {
    if (s.refused_by[e] != 0) {
      w.integer(arm::exec_event_name(static_cast<arm::ExecEvent>(e)), static_cast<long long>(s.refused_by[e]));
    }
  }
  w.end_object();
  w.begin_object("stops_by");
  for (int e = 0; e < 16; ++e) {
    if (s.stops_by[e] != 0) {
      w.integer(arm::exec_event_name(static_cast<arm::ExecEvent>(e)), static_cast<long long>(s.stops_by[e]));
    }
  }
  w.end_object();
  w.integer("setpoints", static_cast<long long>(s.setpoints));
  w.integer("limited_setpoints", static_cast<long long>(s.limited_setpoints));
  w.integer("liveliness_lost", static_cast<long long>(loop.stats().liveliness_lost));
  w.str("final_state", arm::exec_state_name(loop.executor().state()));
  w.end_object();
  return w.text();
}

void print_version() {
  std::printf("pointact-arm %s (git %s), Cyclone DDS %s\n", POINTACT_VERSION, POINTACT_GIT_REVISION, DDS_VERSION);
}

}  // namespace

int main(int argc, char** argv) {
  core::ServiceOptions opt;
  if (const int rc = core::parse_service_options("pointact-arm", argc, argv, print_usage, print_version, &opt);
      rc >= 0) {
    return rc;
  }
  const std::string& config_path = opt.config_path;
  const bool check = opt.check;
  const int domain = opt.dds_domain;
  arm::ArmConfig cfg;
  if (const Status st = arm::load_arm_config(config_path, &cfg); !st.is_ok()) {
    std::fprintf(stderr, "pointact-arm: config: %s\n", st.message());
    return 1;
  }
  if (domain >= 0) cfg.dds.domain_id = domain;
  const arm::ExecutorConfig& e = cfg.executor;
  const safety::Envelope& env = e.envelope;
  std::printf(
      "pointact-arm: %.0f Hz, blend %s (%.0f ms), watchdog %.0f ms (stop within %.0f ms), limits %.2f m/s %.1f m/s2 "
      "%.2f rad/s %.1f rad/s2, workspace [%.2f..%.2f, %.2f..%.2f, %.2f..%.2f] m, gripper [%.3f, %.3f] m\n",
      e.rate_hz, e.blend == arm::BlendMode::kCrossfade ? "crossfade" : "none", e.blend_window_s * 1e3,
      static_cast<double>(e.watchdog_ns) / 1e6, arm::max_stop_time_s(e) * 1e3, e.max_speed_mps, e.max_accel_mps2,
      e.max_rot_speed_radps, e.max_rot_accel_radps2, env.workspace_min_m[0], env.workspace_max_m[0],
      env.workspace_min_m[1], env.workspace_max_m[1], env.workspace_min_m[2], env.workspace_max_m[2], env.gripper_min_m,
      env.gripper_max_m);
  std::printf("pointact-arm: dds domain %d, profile %s; outputs %s (PoseStamped, frame '%s'), %s (Float64)\n",
              cfg.dds.domain_id, cfg.dds.profile.c_str(), cfg.pose_topic.c_str(), cfg.frame_id.c_str(),
              cfg.gripper_topic.c_str());
  if (check) {
    std::printf("pointact-arm: check passed\n");
    return 0;
  }

  dds::Participant pp;
  Io io;
  std::unique_ptr<arm::ArmLoop> loop;
  std::snprintf(io.frame_id, sizeof io.frame_id, "%s", cfg.frame_id.c_str());
  Status st = pp.create(cfg.dds);
  if (st.is_ok()) st = io.state_rd.create(pp.handle());
  if (st.is_ok()) st = io.pose_wr.create(pp.handle(), cfg.pose_topic.c_str());
  if (st.is_ok()) st = io.gripper_wr.create(pp.handle(), cfg.gripper_topic.c_str());
  if (st.is_ok()) st = arm::ArmLoop::create(cfg.executor, pp.handle(), cfg.stats_window_s, &loop);
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-arm: %s\n", st.message());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::fflush(stdout);
  std::atomic<bool> stop{false};
  std::unique_ptr<core::StopTimer> timer = std::make_unique<core::StopTimer>(opt.duration_s, &g_stop, &stop);
  arm::ArmLoopIo aio;
  aio.measure = measure;
  aio.sink = sink;
  aio.log = log_line;
  aio.ctx = &io;
  loop->run(&stop, aio);
  timer.reset();
  const std::string json = summary_json(*loop, cfg);
  std::printf("pointact-arm: %s\n", json.c_str());
  if (!opt.stats_path.empty()) {
    if (const Status written = core::write_text_file(opt.stats_path, json + "\n"); !written.is_ok()) {
      std::fprintf(stderr, "pointact-arm: %s\n", written.message());
      return 1;
    }
  }
  return 0;
}
