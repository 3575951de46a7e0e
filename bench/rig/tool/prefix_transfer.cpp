// pointact-rig prefix-transfer: π0.5's backbone input over DDS as pointactd receives it. A writer process
// publishes the per-layer prefix K/V (PrefixKv, one sample per layer) at a rate; a forked reader process
// takes them and assembles observations with the runtime's own code (pipeline::add_prefix_layer). Separate
// processes, so the samples cross the loopback network (one process would use Cyclone's local delivery).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/prefix_kv.h"
#include "pointact/rig/backbone_sim.h"
#include "rig_tool.h"

namespace pointact::rig {

namespace {

// The whole process's CPU time: the sending or taking thread and Cyclone's own threads.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

dds::DdsSettings settings(int domain) {
  dds::DdsSettings s;
  s.domain_id = domain;
  s.profile = "loopback";
  return s;
}

// The reader: takes layers, assembles them, and prints one line of results when `seconds` are over.
int reader_main(const PrefixConfig& c, int domain, double seconds, int write_fd) {
  dds::Participant pp;
  dds::Reader<msgs::PrefixKv> rd;
  Status st = pp.create(settings(domain));
  if (st.is_ok()) st = rd.create(pp.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "prefix-transfer reader: %s\n", st.message());
    return 1;
  }
  auto sample = std::make_unique<msgs::PrefixKv>();
  pipeline::PrefixKvShape shape{c.layers, c.kv_width, c.tokens};
  pipeline::PrefixKvFrame frame;
  pipeline::reserve_prefix_frame(shape, &frame);
  pipeline::PrefixKvAssembly assembly;
  std::vector<double> latency_ms;
  int complete = 0, refused = 0;
  std::uint64_t id = 0, layers = 0;
  const double cpu0 = process_cpu_s();
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < t_end) {
    bool any = false;
    while (rd.take(sample.get())) {
      any = true;
      ++layers;
      if (pipeline::add_prefix_layer(
              pipeline::PrefixKvLayerView{sample->stamp_ns, sample->episode_id, sample->observation_id, sample->layer,
                                          sample->num_layers, sample->num_tokens, sample->kv_width, sample->dtype,
                                          sample->valid, sizeof sample->valid, sample->data, sample->data_length,
                                          sizeof sample->data},
              shape, ++id, &assembly, &frame)) {
        if (frame.valid) {
          ++complete;
          latency_ms.push_back(static_cast<double>(core::now_ns() - frame.stamp_ns) / 1e6);
        } else {
          ++refused;
          std::fprintf(stderr, "prefix-transfer reader: refused: %s\n", frame.problem);
        }
        assembly = pipeline::PrefixKvAssembly{};
      }
    }
    if (!any) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  const double cpu = process_cpu_s() - cpu0;
  char line[256];
  const int n = std::snprintf(line, sizeof line, "%d %d %llu %.3f %.3f %.3f %.3f\n", complete, refused,
                              static_cast<unsigned long long>(layers), pct(latency_ms, 0.5), pct(latency_ms, 0.99),
                              latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end()), cpu);
  if (write(write_fd, line, static_cast<std::size_t>(n)) != n) return 1;
  return 0;
}

}  // namespace

int prefix_transfer_main(const std::vector<std::string>& args) {
  PrefixConfig c;
  c.layers = 18;
  c.tokens = 816;
  c.padding = 16;
  c.kv_width = 256;
  double rate = 10, seconds = 10;
  int domain = 97;
  const char* tool = "pointact-rig prefix-transfer";
  for (std::size_t i = 0; i < args.size(); i += 2) {
    if (args[i] == "--help" || args[i] == "-h") {
      std::printf(
          "Usage: pointact-rig prefix-transfer [--layers L] [--tokens T] [--kv-width W] [--rate HZ] [--seconds S]\n"
          "       [--domain N]\n"
          "π0.5's prefix K/V (bf16, one PrefixKv sample per layer) from a writer process to a reader process\n"
          "on loopback DDS at HZ observations per second (defaults: 18 layers, 816 tokens, width 256, 10 Hz,\n"
          "10 s): observations assembled by the runtime's ingest code, latency from the observation's stamp\n"
          "to the assembled frame, MB/s, and the CPU time each side spent.\n");
      return 0;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "%s: %s needs a value\n", tool, args[i].c_str());
      return 2;
    }
    const std::string& v = args[i + 1];
    if (args[i] == "--layers") {
      c.layers =
          static_cast<int>(core::int_arg(tool, "--layers", v, 1, static_cast<long long>(msgs::kPrefixMaxLayers)));
    } else if (args[i] == "--tokens") {
      c.tokens =
          static_cast<int>(core::int_arg(tool, "--tokens", v, 2, static_cast<long long>(msgs::kPrefixMaxTokens)));
    } else if (args[i] == "--kv-width") {
      c.kv_width = static_cast<int>(core::int_arg(tool, "--kv-width", v, 1, 4096));
    } else if (args[i] == "--rate") {
      rate = core::number_arg(tool, "--rate", v, 0.1, 1000);
    } else if (args[i] == "--seconds") {
      seconds = core::number_arg(tool, "--seconds", v, 1, 3600);
    } else if (args[i] == "--domain") {
      domain = static_cast<int>(core::int_arg(tool, "--domain", v, 0, 232));
    } else {
      std::fprintf(stderr, "%s: unknown option '%s' (see --help)\n", tool, args[i].c_str());
      return 2;
    }
  }
  c.padding = std::min(c.padding, c.tokens - 1);
  const std::size_t layer_bytes = 2ull * 2 * c.tokens * c.kv_width;
  if (layer_bytes > sizeof(msgs::PrefixKv::data)) {
    std::fprintf(stderr, "%s: %d tokens x %d x 2 (K and V) x 2 B = %zu B exceed one layer sample's %zu B\n", tool,
                 c.tokens, c.kv_width, layer_bytes, sizeof(msgs::PrefixKv::data));
    return 2;
  }
  int fds[2];
  if (pipe(fds) != 0) {
    std::perror("pipe");
    return 1;
  }
  // The reader listens a little longer than the writer writes, so the last observation is counted.
  const pid_t child = fork();
  if (child < 0) {
    std::perror("fork");
    return 1;
  }
  if (child == 0) {
    close(fds[0]);
    _exit(reader_main(c, domain, seconds + 2.0, fds[1]));
  }
  close(fds[1]);
  dds::Participant pp;
  dds::Writer<msgs::PrefixKv> wr;
  Status st = pp.create(settings(domain));
  if (st.is_ok()) st = wr.create(pp.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s\n", tool, st.message());
    return 1;
  }
  for (int i = 0; i < 300 && wr.matched_readers() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::printf(
      "prefix-transfer: %d layers x %d tokens x %d (bf16, K and V): %.2f MB per observation, %.1f Hz, %.0f s,"
      " loopback DDS domain %d\n",
      c.layers, c.tokens, c.kv_width, static_cast<double>(layer_bytes) * c.layers / 1e6, rate, seconds, domain);
  std::vector<std::unique_ptr<msgs::PrefixKv>> layers;
  for (int l = 0; l < c.layers; ++l) {  // made once: the timing is the transfer's, not the generator's
    layers.push_back(std::make_unique<msgs::PrefixKv>());
    make_prefix_kv_layer(c, "transfer", 1, 0, l, 0, layers.back().get());
  }
  std::vector<double> write_ms;
  const double cpu0 = process_cpu_s();
  const auto period = std::chrono::duration<double>(1.0 / rate);
  auto next = std::chrono::steady_clock::now();
  const auto t_end = next + std::chrono::duration<double>(seconds);
  int sent = 0, failed = 0;
  while (next < t_end) {
    std::this_thread::sleep_until(next);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    const std::int64_t stamp = core::now_ns();
    const auto w0 = std::chrono::steady_clock::now();
    ++sent;
    for (auto& layer : layers) {
      layer->observation_id = static_cast<std::uint64_t>(sent);
      layer->stamp_ns = stamp;
      if (!wr.write(*layer).is_ok()) ++failed;
    }
    write_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
  }
  const double writer_cpu = process_cpu_s() - cpu0;
  char buf[256] = {};
  std::size_t got = 0;
  while (got < sizeof buf - 1) {
    const ssize_t n = read(fds[0], buf + got, sizeof buf - 1 - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  int status = 0;
  waitpid(child, &status, 0);
  int complete = 0, refused = 0;
  unsigned long long layers_got = 0;
  double p50 = 0, p99 = 0, mx = 0, reader_cpu = 0;
  if (std::sscanf(buf, "%d %d %llu %lf %lf %lf %lf", &complete, &refused, &layers_got, &p50, &p99, &mx, &reader_cpu) !=
          7 ||
      !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "%s: the reader process failed\n", tool);
    return 1;
  }
  const double mb = static_cast<double>(layer_bytes) * c.layers * complete / 1e6;
  std::printf("  sent %d observations (%d write errors); assembled %d (%d refused), %llu of %d layers arrived\n", sent,
              failed, complete, refused, layers_got, sent * c.layers);
  std::printf("  latency stamp -> assembled frame: p50 %.1f ms, p99 %.1f ms, max %.1f ms\n", p50, p99, mx);
  std::printf("  writing one observation (%d samples): p50 %.1f ms, p99 %.1f ms\n", c.layers, pct(write_ms, 0.5),
              pct(write_ms, 0.99));
  std::printf(
      "  %.1f MB/s delivered; CPU (each process, Cyclone's threads included): writer %.0f %% of a core, "
      "reader (take + assembly) %.0f %%\n",
      mb / seconds, 100 * writer_cpu / seconds, 100 * reader_cpu / (seconds + 2.0));
  return complete > 0 && refused == 0 ? 0 : 1;
}

}  // namespace pointact::rig
