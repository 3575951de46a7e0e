// pointact-vlm: the bridge from pointactd's DDS images to an OpenAI-compatible VLM server (vLLM, SGLang,
// llama.cpp's server). Runs next to the server, not on the robot. See vlm/README.md.
#include <dds/version.h>
#include <sys/resource.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/core/json_writer.h"
#include "pointact/core/service_cli.h"
#include "pointact/dds/participant.h"
#include "pointact/vlm/bridge.h"

namespace {

using namespace pointact;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "Usage: pointact-vlm --config FILE [OPTION]...\n"
               "Grounds pointactd's instructions with a VLM behind an OpenAI-compatible chat-completions endpoint.\n"
               "\n"
               "  --config FILE      server, point format, prompt, retries, DDS (see pointact-vlm.yaml)\n"
               "  --check            validate the config and the API key, ask the server for its models; exit 0 if\n"
               "                     all is usable, 1 if not\n"
               "  --dds-domain N     override dds.domain\n"
               "  --duration-s S     stop after S seconds (default: until SIGINT/SIGTERM)\n"
               "  --stats-json FILE  on exit, write latency, counters, CPU and memory as JSON\n"
               "  --version          print version\n"
               "  --help             show this help\n"
               "\n"
               "The API key comes from server.api_key_env or server.api_key_file, never the command line, and is\n"
               "never printed. Exit status: 0 success, 1 a check failed, 2 usage error.\n");
}

std::string stats_json(const vlm::BridgeStats& s) {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                       static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
  core::JsonWriter w;
  w.begin_object();
  w.integer("requests", static_cast<long long>(s.requests));
  w.integer("http_attempts", static_cast<long long>(s.http_attempts));
  w.integer("failures", static_cast<long long>(s.failures));
  w.integer("groundings", static_cast<long long>(s.groundings));
  w.integer("parsed", static_cast<long long>(s.parsed));
  w.integer("cancelled", static_cast<long long>(s.cancelled));
  w.begin_object("round_trip_ms")
      .num("p50", static_cast<double>(s.round_trip.percentile(50)) / 1e6)
      .num("p99", static_cast<double>(s.round_trip.percentile(99)) / 1e6)
      .integer("count", s.round_trip.count())
      .end_object();
  w.num("cpu_s", cpu_s);
  w.num("max_rss_mb", static_cast<double>(ru.ru_maxrss) / 1024.0);
  w.end_object();
  return w.text();
}

int check(const vlm::BridgeConfig& cfg) {
  std::string key;
  if (const Status st = vlm::read_api_key(cfg, &key); !st.is_ok()) {
    std::printf("api key: FAIL %s\n", st.message());
    return 1;
  }
  std::printf("api key: %s\n", key.empty() ? "none configured" : "present (not shown)");
  vlm::HttpRequest req;
  req.url = vlm::models_url(cfg.url);
  req.get = true;
  if (!key.empty()) req.headers.push_back("Authorization: Bearer " + key);
  req.connect_timeout_ms = cfg.connect_timeout_ms;
  req.timeout_ms = std::min(cfg.timeout_ms, 10000L);
  req.verify_tls = cfg.verify_tls;
  req.ca_file = cfg.ca_file;
  const vlm::HttpResponse r = vlm::http_send(req);
  if (r.transport_error) {
    std::printf("server: FAIL %s unreachable: %s\n", req.url.c_str(), r.error.c_str());
    return 1;
  }
  if (r.status != 200) {
    std::printf("server: FAIL %s answered HTTP %d: %.200s\n", req.url.c_str(), r.status, r.body.c_str());
    return 1;
  }
  const bool listed = r.body.find("\"" + cfg.model + "\"") != std::string::npos;
  std::printf("server: ok   %s answered in %.0f ms; model '%s' %s\n", req.url.c_str(),
              static_cast<double>(r.latency_ns) / 1e6, cfg.model.c_str(),
              listed ? "is listed" : "is NOT listed (check server.model)");
  if (!listed) return 1;
  std::printf("pointact-vlm: check passed\n");
  return 0;
}

void print_version() {
  std::printf("pointact-vlm %s (git %s), Cyclone DDS %s\n", POINTACT_VERSION, POINTACT_GIT_REVISION, DDS_VERSION);
}

}  // namespace

int main(int argc, char** argv) {
  core::ServiceOptions opt;
  if (const int rc = core::parse_service_options("pointact-vlm", argc, argv, print_usage, print_version, &opt);
      rc >= 0) {
    return rc;
  }
  const std::string& config_path = opt.config_path;
  const bool do_check = opt.check;
  const int domain = opt.dds_domain;
  vlm::BridgeConfig cfg;
  if (const Status st = vlm::load_bridge_config(config_path, &cfg); !st.is_ok()) {
    std::fprintf(stderr, "pointact-vlm: config: %s\n", st.message());
    return 1;
  }
  if (domain >= 0) cfg.dds.domain_id = domain;
  std::printf(
      "pointact-vlm: %s, model '%s', format %s, max_tokens %d, timeouts %ld/%ld ms, %d attempts, TLS verify %s\n",
      cfg.url.c_str(), cfg.model.c_str(), vlm::reply_format_name(cfg.format), cfg.max_tokens, cfg.connect_timeout_ms,
      cfg.timeout_ms, cfg.retry.max_attempts, cfg.verify_tls ? "on" : "OFF");
  std::fflush(stdout);
  vlm::http_global_init();
  std::signal(SIGPIPE, SIG_IGN);  // with CURLOPT_NOSIGNAL a dead server's socket must not kill the bridge
  if (do_check) return check(cfg);
  std::string key;
  if (const Status st = vlm::read_api_key(cfg, &key); !st.is_ok()) {
    std::fprintf(stderr, "pointact-vlm: %s\n", st.message());
    return 1;
  }
  dds::Participant pp;
  std::unique_ptr<vlm::Bridge> bridge;
  Status st = pp.create(cfg.dds);
  if (st.is_ok()) st = vlm::Bridge::create(cfg, key, pp.handle(), &bridge);
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-vlm: %s\n", st.message());
    return 1;
  }
  std::printf("pointact-vlm: dds domain %d, profile %s; waiting for an instruction and a VLM image\n",
              cfg.dds.domain_id, cfg.dds.profile.c_str());
  std::fflush(stdout);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::atomic<bool> stop{false};
  std::unique_ptr<core::StopTimer> timer = std::make_unique<core::StopTimer>(opt.duration_s, &g_stop, &stop);
  bridge->run(&stop);
  timer.reset();
  const std::string json = stats_json(bridge->stats());
  std::printf("pointact-vlm: %s\n", json.c_str());
  if (!opt.stats_path.empty()) {
    if (const Status written = core::write_text_file(opt.stats_path, json + "\n"); !written.is_ok()) {
      std::fprintf(stderr, "pointact-vlm: %s\n", written.message());
      return 1;
    }
  }
  return 0;
}
