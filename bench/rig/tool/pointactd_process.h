// pointactd as the demo runs it: a child process on loopback DDS with a config and calibration written
// for the rig (the camera's ground truth), its stdout and stderr in OUT/pointactd.log; SIGTERM stops it.
#pragma once

#include <sys/types.h>

#include <string>

namespace pointact::rig {

struct PointactdProcess {
  pid_t pid = -1;
  /// Writes OUT/calibration.yaml and OUT/pointactd.yaml, then starts `pointactd --config`.
  bool start(const std::string& pointactd, const std::string& model, const std::string& out_dir, int domain,
             std::string* error);
  /// SIGTERM, then waits for it (a no-op when not running).
  void stop();
  ~PointactdProcess() { stop(); }
};

}  // namespace pointact::rig
