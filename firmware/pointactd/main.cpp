// pointactd: the on-robot pointact daemon. `--config FILE` runs the control loop over DDS until
// SIGINT/SIGTERM (a systemd Type=notify service with a progress watchdog when $NOTIFY_SOCKET is set);
// `--check` validates config, calibration and model and exits; `--wait-healthy` is an update's health
// gate; `--self-check` checks the geometry chain and that Cyclone DDS starts.
#include <dds/version.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <thread>

#include "dds_probe.h"
#include "health_gate.h"
#include "pointact/core/cli.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/self_check.h"
#include "pointact/node/node.h"
#include "sd_notify.h"

namespace {

#if defined(__aarch64__)
constexpr const char* kArch = "aarch64";
#elif defined(__x86_64__)
constexpr const char* kArch = "x86-64";
#else
constexpr const char* kArch = "unknown-arch";
#endif

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "Usage: pointactd [OPTION]...\n"
               "On-robot runtime of a grounded-point VLA action head (pointact).\n"
               "\n"
               "  --config FILE            run the control loop with this config (see pointactd.yaml)\n"
               "  --check                  with --config: load and validate config, calibration and model,\n"
               "                           print a summary, exit 0 if all are usable, 1 if not\n"
               "  --wait-healthy SECONDS   with --config: wait for the running pointactd's Health on the\n"
               "                           config's DDS domain to be ok (an update's health gate); exit 0\n"
               "                           if it was, 1 if not within SECONDS\n"
               "  --healthy-for SECONDS    with --wait-healthy: how long Health must stay ok (default 3)\n"
               "  --allow-reasons LIST     with --wait-healthy: hold reasons that still count as healthy,\n"
               "                           comma-separated (an idle robot: instruction_missing,\n"
               "                           grounding_missing); default none\n"
               "  --self-check             check the camera geometry chain on synthetic data and that\n"
               "                           Cyclone DDS starts (loopback only); exit 0 if all pass\n"
               "  --calibration FILE       with --self-check: also load and validate FILE and print it\n"
               "  --dds-domain N           DDS domain for the self-check participant (default 0)\n"
               "  --version                print version, build and architecture\n"
               "  --help                   show this help\n"
               "\n"
               "\n"
               "Under systemd (Type=notify) pointactd sends READY=1 once the control loop ticks and\n"
               "WATCHDOG=1 only while it keeps ticking, so WatchdogSec= restarts a stalled loop.\n"
               "Exit status: 0 success, 1 a check failed, 2 usage error.\n");
}

void print_version() {
  std::printf("pointactd %s (git %s) %s, Cyclone DDS %s\n", POINTACT_VERSION, POINTACT_GIT_REVISION, kArch,
              DDS_VERSION);
}

int self_check(const std::string& calibration_path, int domain) {
  bool ok = true;
  const pointact::geometry::SelfCheckReport geom = pointact::geometry::run_geometry_self_check();
  std::printf("geometry self-check:\n");
  for (const auto& line : geom.lines) std::printf("  %s\n", line.c_str());
  ok = ok && geom.ok;

  if (!calibration_path.empty()) {
    pointact::geometry::Calibration calib;
    const pointact::Status st = pointact::geometry::load_calibration(calibration_path, &calib);
    if (!st.is_ok()) {
      std::printf("calibration: FAIL %s\n", st.message());
      ok = false;
    } else {
      const auto& k = calib.color;
      const auto t = calib.T_base_cam.translation();
      std::printf(
          "calibration: ok   %s: camera '%s' %dx%d fx=%.3f fy=%.3f model=%s, depth scale %.6g m, "
          "T_base_cam t=(%.4f, %.4f, %.4f) m via %s\n",
          calibration_path.c_str(), calib.camera_name.c_str(), k.width, k.height, k.fx, k.fy,
          pointact::geometry::model_name(k.model), calib.depth_scale_m, t.x(), t.y(), t.z(),
          calib.base_extrinsic.method.c_str());
    }
  }

  const std::string dds_err = pointact::firmware::probe_dds(domain, pointact::firmware::loopback_dds_config());
  if (dds_err.empty()) {
    std::printf("dds: ok   participant created on domain %d (loopback profile)\n", domain);
  } else {
    std::printf("dds: FAIL %s\n", dds_err.c_str());
    ok = false;
  }
  if (const std::string plugins = pointact::firmware::probe_security_plugins(); plugins.empty()) {
    std::printf("dds security: ok   plugins auth, access control and crypto load\n");
  } else {
    std::printf("dds security: FAIL %s (dds.security cannot work)\n", plugins.c_str());
    ok = false;
  }
  std::printf("%s\n", ok ? "self-check passed" : "self-check FAILED");
  return ok ? 0 : 1;
}

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

int run_config(const std::string& path, bool check_only, const pointact::firmware::HealthGate* gate) {
  pointact::node::NodeConfig cfg;
  if (const pointact::Status loaded = pointact::node::load_node_config(path, &cfg); !loaded.is_ok()) {
    std::fprintf(stderr, "pointactd: config: %s\n", loaded.message());
    return 1;
  }
  if (gate != nullptr) return pointact::firmware::wait_healthy(cfg, *gate);
  // systemd's notify socket before the node exists, so a broken one is reported before anything runs.
  pointact::firmware::NotifySocket notify_socket;
  if (const pointact::Status st = pointact::firmware::open_notify_socket(std::getenv("NOTIFY_SOCKET"), &notify_socket);
      !st.is_ok()) {
    std::fprintf(stderr, "pointactd: %s\n", st.message());
    return 1;
  }
  const std::int64_t ping_ns =
      pointact::firmware::watchdog_ping_period_ns(std::getenv("WATCHDOG_USEC"), std::getenv("WATCHDOG_PID"), getpid());
  std::string summary;
  std::unique_ptr<pointact::node::Node> node;
  // No WATCHDOG=1 before READY=1: systemd arms the watchdog on the first ping, and start-up (model load,
  // camera start) is bounded by TimeoutStartSec instead.
  const pointact::Status st = pointact::node::Node::create(cfg, &node, &summary);
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointactd: %s\n", st.message());
    return 1;
  }
  std::printf("config: %s\n%s", path.c_str(), summary.c_str());
  if (check_only) {
    std::printf("check passed\n");
    return 0;
  }
  std::fflush(stdout);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::fprintf(stderr, "pointactd: running (SIGINT or SIGTERM stops)%s\n",
               notify_socket.fd < 0 ? "" : (ping_ns > 0 ? "; systemd notify with watchdog" : "; systemd notify"));
  std::atomic<bool> watchdog_stop{false};
  pointact::firmware::ProgressWatchdogStats watchdog_stats;
  std::thread watchdog;
  if (notify_socket.fd >= 0) {
    watchdog = std::thread([&] {
      pointact::firmware::run_progress_watchdog(notify_socket, node->stats().ticks, ping_ns, watchdog_stop,
                                                &watchdog_stats);
    });
  }
  const int rc = node->run(&g_stop);
  watchdog_stop.store(true);
  if (watchdog.joinable()) watchdog.join();
  pointact::firmware::close_notify_socket(&notify_socket);
  double p50 = 0, p50m = 0, p50h = 0, p50n = 0, p99 = 0, p99m = 0, p99h = 0, p99n = 0;
  node->latency_us(50, &p50, &p50m, &p50h, &p50n);
  node->latency_us(99, &p99, &p99m, &p99h, &p99n);
  const auto& stats = node->stats();
  std::fprintf(
      stderr,
      "pointactd: stopped after %llu ticks, %llu chunks (%llu with motion, %llu written to DDS: the rest "
      "replaced by a newer chunk before the publisher ran); tick p50/p99 %.0f/%.0f us, with head %.0f/%.0f us, "
      "head %.0f/%.0f us\n",
      static_cast<unsigned long long>(stats.ticks.load()), static_cast<unsigned long long>(stats.chunks.load()),
      static_cast<unsigned long long>(stats.motion_chunks.load()),
      static_cast<unsigned long long>(stats.chunks_written.load()), p50, p99, p50m, p99m, p50h, p99h);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  bool run_self_check = false, check_only = false, wait_gate = false;
  pointact::firmware::HealthGate gate;
  bool gate_options = false;
  std::string calibration_path, config_path;
  int domain = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "pointactd: %s needs a value (see --help)\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--help" || arg == "-h") {
      print_usage(stdout);
      return 0;
    } else if (arg == "--version") {
      print_version();
      return 0;
    } else if (arg == "--config") {
      config_path = value("--config");
    } else if (arg == "--check") {
      check_only = true;
    } else if (arg == "--self-check") {
      run_self_check = true;
    } else if (arg == "--wait-healthy") {
      wait_gate = true;
      gate.timeout_s = pointact::core::number_arg("pointactd", "--wait-healthy", value("--wait-healthy"), 0.1, 3600);
    } else if (arg == "--healthy-for") {
      gate_options = true;
      gate.healthy_for_s = pointact::core::number_arg("pointactd", "--healthy-for", value("--healthy-for"), 0.1, 600);
    } else if (arg == "--allow-reasons") {
      gate_options = true;
      if (const pointact::Status st =
              pointact::firmware::parse_reason_list(value("--allow-reasons"), &gate.allowed_reasons);
          !st.is_ok()) {
        std::fprintf(stderr, "pointactd: --allow-reasons: %s\n", st.message());
        return 2;
      }
    } else if (arg == "--calibration") {
      calibration_path = value("--calibration");
    } else if (arg == "--dds-domain") {
      domain = static_cast<int>(pointact::core::int_arg("pointactd", "--dds-domain", value("--dds-domain"), 0, 232));
    } else {
      std::fprintf(stderr, "pointactd: unknown option '%s' (see --help)\n", argv[i]);
      return 2;
    }
  }
  if (gate_options && !wait_gate) {
    std::fprintf(stderr, "pointactd: --healthy-for and --allow-reasons are only used with --wait-healthy\n");
    return 2;
  }
  if (!config_path.empty()) {
    if (run_self_check || !calibration_path.empty()) {
      std::fprintf(stderr, "pointactd: --config does not combine with --self-check/--calibration (see --help)\n");
      return 2;
    }
    if (check_only && wait_gate) {
      std::fprintf(stderr, "pointactd: --check and --wait-healthy are separate steps (see --help)\n");
      return 2;
    }
    return run_config(config_path, check_only, wait_gate ? &gate : nullptr);
  }
  if (check_only || wait_gate) {
    std::fprintf(stderr, "pointactd: %s needs --config FILE\n", check_only ? "--check" : "--wait-healthy");
    return 2;
  }
  if (!run_self_check) {
    if (!calibration_path.empty()) {
      std::fprintf(stderr, "pointactd: --calibration is only used with --self-check\n");
      return 2;
    }
    print_usage(stderr);
    return 2;
  }
  return self_check(calibration_path, domain);
}
