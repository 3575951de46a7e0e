// pointactd and pointact-vlm as the demo runs them: child processes on loopback DDS (with DDS Security
// when asked: roles pointactd and vlm-bridge) with configs written
// for the rig (pointactd: the camera's ground truth; the bridge: the stand-in VLM server), their stdout
// and stderr in OUT/pointactd.log and OUT/pointact-vlm.log; SIGTERM stops them, and they get SIGTERM
// when the rig dies.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace pointact::rig {

/// How the rig runs pointactd beyond the defaults.
struct PointactdMode {
  bool lockstep = false;              ///< control.mode lockstep: one tick per sim_tick sample, simulated time
  bool allow_no_spatial_mlp = false;  ///< model.allow_no_spatial_mlp: a baseline model runs too
};

struct PointactdProcess {
  pid_t pid = -1;
  double cpu_s = 0;  ///< user + system CPU seconds of the last run, once stopped
  /// Writes OUT/calibration.yaml and OUT/pointactd.yaml, then starts `pointactd --config`.
  /// `security_dir`: DDS Security with the files of pointact-security there (role pointactd); "" none.
  bool start(const std::string& pointactd, const std::string& model, const std::string& out_dir, int domain,
             const std::string& security_dir, const PointactdMode& mode, std::string* error);
  /// SIGTERM, then waits for it (a no-op when not running).
  void stop();
  /// True (with its wait status) once it has exited; it is then not running (pid −1).
  bool exited(int* status);
  ~PointactdProcess() { stop(); }
};

struct VlmBridgeProcess {
  pid_t pid = -1;
  /// Writes OUT/pointact-vlm.yaml for the server at `url` (model `model`, point format `format`), then
  /// starts `pointact-vlm --config`.
  bool start(const std::string& pointact_vlm, const std::string& out_dir, const std::string& url,
             const std::string& model, const std::string& format, int domain, const std::string& security_dir,
             std::string* error);
  /// A peer restarting: SIGTERM to the running bridge and a new one started at once with the same config,
  /// its output appended to the log. Does not wait: reap() collects the old one (SIGKILL after 5 s).
  bool restart(std::string* error);
  void reap();
  void stop();
  ~VlmBridgeProcess() { stop(); }
  pid_t exiting_pid = -1;  ///< the bridge a restart stopped, until reaped
  std::int64_t exiting_since_mono_ns = 0;
  int restarts = 0;
  std::string bin_path, work_dir;  ///< from start(), for restart()
};

}  // namespace pointact::rig
