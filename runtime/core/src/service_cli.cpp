#include "pointact/core/service_cli.h"

#include <cstdlib>

#include "pointact/core/cli.h"
#include "pointact/core/clock.h"

namespace pointact::core {

int parse_service_options(const char* tool, int argc, char** argv, void (*usage)(std::FILE*), void (*version)(),
                          ServiceOptions* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value (see --help)\n", tool, a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--version") {
      version();
      return 0;
    } else if (a == "--config") {
      o->config_path = value();
    } else if (a == "--check") {
      o->check = true;
    } else if (a == "--dds-domain") {
      o->dds_domain = static_cast<int>(int_arg(tool, "--dds-domain", value(), 0, 232));
    } else if (a == "--duration-s") {
      o->duration_s = number_arg(tool, "--duration-s", value(), 0.01, 1e7);
    } else if (a == "--stats-json") {
      o->stats_path = value();
    } else {
      std::fprintf(stderr, "%s: unknown option '%s' (see --help)\n", tool, a.c_str());
      return 2;
    }
  }
  if (o->config_path.empty()) {
    std::fprintf(stderr, "%s: --config is required (see --help)\n", tool);
    return 2;
  }
  return -1;
}

StopTimer::StopTimer(double duration_s, const std::atomic<bool>* signalled, std::atomic<bool>* stop) {
  thread_ = std::thread([this, duration_s, signalled, stop] {
    const std::int64_t end = duration_s > 0 ? monotonic_ns() + static_cast<std::int64_t>(duration_s * 1e9) : 0;
    while (!done_.load() && !signalled->load() && (end == 0 || monotonic_ns() < end)) {
      sleep_until_monotonic(monotonic_ns() + 20'000'000);
    }
    stop->store(true);
  });
}

StopTimer::~StopTimer() {
  done_.store(true);
  if (thread_.joinable()) thread_.join();
}

}  // namespace pointact::core
