// The command line the long-running tools share (pointact-arm, pointact-vlm): --config FILE, --check,
// --dds-domain N, --duration-s S, --stats-json FILE, --help, --version, with the strict number parser
// and the same messages; and the timer that ends a run after --duration-s or on SIGINT/SIGTERM.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <thread>

namespace pointact::core {

struct ServiceOptions {
  std::string config_path, stats_path;
  bool check = false;
  int dds_domain = -1;    ///< −1: the config's
  double duration_s = 0;  ///< 0: until a signal
};

/// Parses argv. −1: go on; otherwise the exit status (0 after --help / --version, 2 on a usage error,
/// with the message on stderr). --config is required.
int parse_service_options(const char* tool, int argc, char** argv, void (*usage)(std::FILE* out), void (*version)(),
                          ServiceOptions* out);

/// Sets *stop once *signalled is set, or after duration_s (0: never); polls every 20 ms. The destructor
/// joins (call stop_now() first to end it early).
class StopTimer {
 public:
  StopTimer(double duration_s, const std::atomic<bool>* signalled, std::atomic<bool>* stop);
  ~StopTimer();
  StopTimer(const StopTimer&) = delete;
  StopTimer& operator=(const StopTimer&) = delete;

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace pointact::core
