#include "pointactd_process.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "demo_types.h"
#include "pointact/geometry/calibration_file.h"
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

arm::ExecutorConfig rig_executor_config() {
  arm::ExecutorConfig c;
  c.envelope = rig_envelope();
  return c;
}

bool PointactdProcess::start(const std::string& pointactd, const std::string& model, const std::string& out_dir,
                             int domain, std::string* error) {
  // The calibration pointactd reads is the rig camera's ground truth.
  *error = geometry::save_calibration(out_dir + "/calibration.yaml", ground_truth_calibration(make_tabletop_scene()))
               .message();
  if (!error->empty()) return false;
  std::ofstream cfg(out_dir + "/pointactd.yaml");
  cfg << "# written by pointact-rig demo\nmodel:\n  path: " << model << "\n  threads: 2\n  max_vl_tokens: 64\n"
      << "calibration: calibration.yaml\ndds:\n  domain: " << domain << "\n  profile: loopback\n"
      << "control:\n  mode: fixed_rate\n  rate_hz: 10\n  dt_s: 0.1\n"
      << "limits:\n  state_max_age_ms: 100\n  features_max_age_ms: 1000\n  grounding_frame_tolerance_ms: 20\n"
      << "subgoal:\n  closed_width_m: 0.07\n  empty_width_m: 0.004\n  rise_m: 0.01\n"
      << "sensor:\n  source: dds_camera\nvlm_image:\n  rate_hz: 5\nhealth:\n  rate_hz: 10\n";
  const safety::Envelope e = rig_envelope();
  cfg << "safety:\n  workspace_min_m: [" << e.workspace_min_m[0] << ", " << e.workspace_min_m[1] << ", "
      << e.workspace_min_m[2] << "]\n  workspace_max_m: [" << e.workspace_max_m[0] << ", " << e.workspace_max_m[1]
      << ", " << e.workspace_max_m[2] << "]\n  max_step_translation_m: " << e.max_step_translation_m
      << "\n  max_step_rotation_rad: " << e.max_step_rotation_rad << "\n  max_speed_mps: " << e.max_speed_mps
      << "\n  max_rot_speed_radps: " << e.max_rot_speed_radps << "\n  gripper_min_m: " << e.gripper_min_m
      << "\n  gripper_max_m: " << e.gripper_max_m << "\n";
  cfg.close();
  std::fflush(stdout);  // or the child inherits (and prints again) what is still buffered
  std::fflush(stderr);
  pid = fork();
  if (pid < 0) {
    *error = "fork failed";
    return false;
  }
  if (pid == 0) {
    const std::string log = out_dir + "/pointactd.log", conf = out_dir + "/pointactd.yaml";
    std::FILE* f = std::freopen(log.c_str(), "w", stdout);
    if (f != nullptr) dup2(fileno(stdout), 2);
    execl(pointactd.c_str(), pointactd.c_str(), "--config", conf.c_str(), static_cast<char*>(nullptr));
    std::perror("exec pointactd");
    _exit(127);
  }
  return true;
}

void PointactdProcess::stop() {
  if (pid <= 0) return;
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  pid = -1;
}

}  // namespace pointact::rig
