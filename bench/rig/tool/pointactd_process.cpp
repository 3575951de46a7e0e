#include "pointactd_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "demo_types.h"
#include "pointact/core/clock.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/rig/episode_setup.h"
#include "pointact/rig/scene.h"
#include "pointact/safety/envelope.h"

namespace pointact::rig {

namespace {

// The demo head has random weights: its steps jump by up to 69 mm between extremes of the statistics,
// so the rig's envelope allows 0.1 m per step (a real policy's config keeps pointactd.yaml's 0.05).
safety::Envelope rig_envelope() {
  safety::Envelope e;
  e.max_step_translation_m = 0.1;
  e.max_speed_mps = 1.0;
  e.max_step_rotation_rad = 0.5;
  e.max_rot_speed_radps = 5.0;
  return e;
}

}  // namespace

namespace {

// fork + exec with stdout and stderr into `log` (appended to, or truncated first); the child's pid, or
// −1. Everything the child needs is prepared before the fork: the rig forks while DDS, VLM-server and
// executor threads run, so the child calls only async-signal-safe functions. It gets SIGTERM when the
// rig dies (even by SIGKILL), so no child outlives it; the fork must then happen on a thread that lives
// as long as the child (PR_SET_PDEATHSIG follows the forking thread), which is the main thread here.
pid_t spawn(const std::vector<std::string>& argv, const std::string& log, bool append, std::string* error) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd < 0) {
    *error = "cannot open " + log + ": " + std::strerror(errno);
    return -1;
  }
  const pid_t parent = getpid();
  std::fflush(stdout);  // or the child inherits (and prints again) what is still buffered
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    *error = std::string("fork failed: ") + std::strerror(errno);
    close(fd);
    return -1;
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the rig died before the line above
    dup2(fd, 1);
    dup2(fd, 2);
    execv(args[0], args.data());
    static constexpr char kMsg[] = "exec failed\n";
    (void)!write(2, kMsg, sizeof kMsg - 1);
    _exit(127);
  }
  close(fd);
  return pid;
}

// SIGTERM and wait; the child's user + system CPU seconds.
double stop_child(pid_t* pid) {
  if (*pid <= 0) return 0;
  kill(*pid, SIGTERM);
  int status = 0;
  rusage ru{};
  wait4(*pid, &status, 0, &ru);
  *pid = -1;
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}

// The `dds:` lines of a config: loopback, with DDS Security as `role` when a folder is given.
std::string dds_section(int domain, const std::string& security_dir, const char* role) {
  std::string s = "dds:\n  domain: " + std::to_string(domain) + "\n  profile: loopback\n";
  if (!security_dir.empty()) s += "  security:\n    dir: " + security_dir + "\n    role: " + role + "\n";
  return s;
}

}  // namespace

arm::ExecutorConfig rig_executor_config() {
  arm::ExecutorConfig c;
  c.envelope = rig_envelope();
  return c;
}

bool PointactdProcess::start(const std::string& pointactd, const std::string& model, const std::string& out_dir,
                             int domain, const std::string& security_dir, const PointactdMode& mode,
                             std::string* error) {
  // The calibration pointactd reads is the rig camera's ground truth.
  *error = geometry::save_calibration(out_dir + "/calibration.yaml", ground_truth_calibration(make_tabletop_scene()))
               .message();
  if (!error->empty()) return false;
  std::ofstream cfg(out_dir + "/pointactd.yaml");
  const pipeline::SubgoalConfig sg = rig_subgoal_config();
  cfg << "# written by pointact-rig\nmodel:\n  path: " << model << "\n  threads: 2\n  max_vl_tokens: 64\n"
      << "  allow_no_spatial_mlp: " << (mode.allow_no_spatial_mlp ? "true" : "false") << "\n"
      << "calibration: calibration.yaml\n"
      << dds_section(domain, security_dir, "pointactd")
      << "control:\n  mode: " << (mode.lockstep ? "lockstep" : "fixed_rate") << "\n  rate_hz: 10\n  dt_s: 0.1\n"
      << "limits:\n  state_max_age_ms: 100\n  features_max_age_ms: 1000\n  grounding_frame_tolerance_ms: 20\n"
      << "subgoal:\n  closed_width_m: " << sg.closed_width_m << "\n  empty_width_m: " << sg.empty_width_m
      << "\n  rise_m: " << sg.rise_m << "\n"
      << "sensor:\n  source: dds_camera\nvlm_image:\n  rate_hz: 5\nhealth:\n  rate_hz: 10\n";
  const safety::Envelope e = rig_envelope();
  cfg << "safety:\n  workspace_min_m: [" << e.workspace_min_m[0] << ", " << e.workspace_min_m[1] << ", "
      << e.workspace_min_m[2] << "]\n  workspace_max_m: [" << e.workspace_max_m[0] << ", " << e.workspace_max_m[1]
      << ", " << e.workspace_max_m[2] << "]\n  max_step_translation_m: " << e.max_step_translation_m
      << "\n  max_step_rotation_rad: " << e.max_step_rotation_rad << "\n  max_speed_mps: " << e.max_speed_mps
      << "\n  max_rot_speed_radps: " << e.max_rot_speed_radps << "\n  gripper_min_m: " << e.gripper_min_m
      << "\n  gripper_max_m: " << e.gripper_max_m << "\n";
  cfg.close();
  const std::string conf = out_dir + "/pointactd.yaml";
  pid = spawn({pointactd, "--config", conf}, out_dir + "/pointactd.log", false, error);
  return pid > 0;
}

void PointactdProcess::stop() {
  if (pid > 0) cpu_s = stop_child(&pid);
}

bool PointactdProcess::exited(int* status) {
  if (pid <= 0) return true;
  if (waitpid(pid, status, WNOHANG) != pid) return false;
  pid = -1;
  return true;
}

bool VlmBridgeProcess::start(const std::string& bin, const std::string& out_dir, const std::string& url,
                             const std::string& model, const std::string& format, int domain,
                             const std::string& security_dir, std::string* error) {
  bin_path = bin, work_dir = out_dir;
  std::ofstream cfg(out_dir + "/pointact-vlm.yaml");
  cfg << "# written by pointact-rig: the bridge to the rig's stand-in VLM server\nserver:\n  url: " << url
      << "\n  model: " << model << "\n  connect_timeout_ms: 1000\n  timeout_ms: 10000\n  max_tokens: 256\n"
      << "retry:\n  max_attempts: 4\n  initial_backoff_ms: 100\n  max_backoff_ms: 1000\n"
      << "format:\n  name: " << format << "\ngrounding:\n  reground_interval_ms: 1000\n  slow_ms: 3000\n"
      << dds_section(domain, security_dir, "vlm-bridge") << "health:\n  rate_hz: 5\n";
  cfg.close();
  pid = spawn({bin, "--config", out_dir + "/pointact-vlm.yaml"}, out_dir + "/pointact-vlm.log", false, error);
  return pid > 0;
}

bool VlmBridgeProcess::restart(std::string* error) {
  reap();
  if (exiting_pid > 0) {
    *error = "the previous pointact-vlm has not exited yet";
    return false;
  }
  if (pid > 0) kill(pid, SIGTERM);
  exiting_pid = pid;
  exiting_since_mono_ns = core::monotonic_ns();
  pid = spawn({bin_path, "--config", work_dir + "/pointact-vlm.yaml"}, work_dir + "/pointact-vlm.log", true, error);
  ++restarts;
  return pid > 0;
}

void VlmBridgeProcess::reap() {
  if (exiting_pid <= 0) return;
  int status = 0;
  if (waitpid(exiting_pid, &status, WNOHANG) == exiting_pid) {
    exiting_pid = -1;
  } else if (core::monotonic_ns() - exiting_since_mono_ns > 5'000'000'000LL) {
    kill(exiting_pid, SIGKILL);  // it ignored SIGTERM for 5 s; reaped on the next call
  }
}

void VlmBridgeProcess::stop() {
  (void)stop_child(&pid);
  if (exiting_pid > 0) (void)stop_child(&exiting_pid);
}

}  // namespace pointact::rig
