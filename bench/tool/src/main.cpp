// pointact-bench: on-device throughput benchmarks of the action head and pointactd's control tick, each
// report carrying the machine's measured int8/fp32 peaks and DRAM bandwidth (bench/README.md).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "commands.h"
#include "pointact/core/cli.h"

namespace {

using pointact::bench::Options;

void usage(std::FILE* out) {
  std::fprintf(
      out,
      "Usage: pointact-bench head|pipeline|memory --checkpoint DIR|MODEL [--checkpoint ...] [options]\n"
      "\n"
      "  head      chunk latency p50/p90/p99 per horizon (one --checkpoint each), precision, threads and\n"
      "            K/V cache (cold: a new VL sample every chunk; warm: the cached one), with the floor\n"
      "            max(MACs / measured peak, (weight + K/V bytes) / measured DRAM bandwidth) and measured / floor\n"
      "  pipeline  one pointactd control tick end to end, split into stages, and the spatial path alone\n"
      "            (lift + d + MLP), in microseconds\n"
      "  memory    resident memory per configuration against the plan (packed weights + arena)\n"
      "\n"
      "Options:\n"
      "  --checkpoint DIR|MODEL  GR00T N1.6 checkpoint folder (needs --embodiment), pi0.5 checkpoint folder,\n"
      "                          or a device model of either; repeat it for several horizons (the\n"
      "                          horizon is the model's)\n"
      "  --embodiment ID         embodiment number for checkpoint folders\n"
      "  --precision LIST        int8,fp32 (default both)\n"
      "  --threads LIST          1,2 (default)\n"
      "  --kv LIST               cold,warm (default both; head only)\n"
      "  --vl-tokens N           VL tokens per sample (default 122; GR00T models)\n"
      "  --prefix-tokens N       prefix rows per layer of the backbone's KV cache (default 816; pi0.5\n"
      "                          models: cold = a new observation every chunk, warm = the cached one)\n"
      "  --chunks N              timed chunks per configuration (default 30; head)\n"
      "  --warmup N              untimed chunks or ticks first (default 2, at least 1)\n"
      "  --ticks N               timed ticks (default 200; pipeline)\n"
      "  --profile N             head: N more chunks per configuration with every op timed, and a table of\n"
      "                          where the time goes: per kind of work its ms, its own floor and the ms\n"
      "                          above it, GB/s and GMAC/s (default 0: none)\n"
      "  --json FILE             JSON report (default: stdout)\n"
      "  --markdown FILE         markdown table\n"
      "  --save-io DIR           head: write the inputs (inputs-hH.safetensors) and pointact's first chunk\n"
      "                          per precision (pointact-hH-PREC.safetensors) for the PyTorch peer\n"
      "\n"
      "POINTACT_MAX_ISA caps the kernels' instruction set. Progress goes to stderr. Exit: 0 ok, 1 failure,\n"
      "2 usage.\n");
}

[[noreturn]] void bad(const std::string& msg) {
  std::fprintf(stderr, "pointact-bench: %s (see --help)\n", msg.c_str());
  std::exit(2);
}

int positive(const std::string& key, const char* v) {
  return static_cast<int>(pointact::core::int_arg("pointact-bench", key.c_str(), v, 1, 1000000));
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h") {
    usage(stdout);
    return 0;
  }
  if (cmd != "head" && cmd != "pipeline" && cmd != "memory") bad("unknown subcommand '" + cmd + "'");
  Options o;
  bool prec_set = false, threads_set = false, kv_set = false;
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      usage(stdout);
      return 0;
    }
    if (i + 1 >= argc) bad(k + " needs a value");
    const char* v = argv[++i];
    if (k == "--checkpoint" || k == "--model") {
      o.checkpoints.push_back(v);
    } else if (k == "--embodiment") {
      o.embodiment = static_cast<int>(pointact::core::int_arg("pointact-bench", "--embodiment", v, 0, 1023));
    } else if (k == "--precision") {
      o.precisions = split(v);
      prec_set = true;
      for (const auto& p : o.precisions) {
        if (p != "int8" && p != "fp32") bad("--precision takes int8 and/or fp32, not '" + p + "'");
      }
    } else if (k == "--threads") {
      o.threads.clear();
      for (const auto& t : split(v)) o.threads.push_back(positive(k, t.c_str()));
      threads_set = true;
    } else if (k == "--kv") {
      o.kv = split(v);
      kv_set = true;
      for (const auto& p : o.kv) {
        if (p != "cold" && p != "warm") bad("--kv takes cold and/or warm, not '" + p + "'");
      }
    } else if (k == "--vl-tokens") {
      o.vl_tokens = positive(k, v);
    } else if (k == "--prefix-tokens") {
      o.prefix_tokens = static_cast<int>(pointact::core::int_arg("pointact-bench", "--prefix-tokens", v, 1, 1024));
    } else if (k == "--chunks") {
      o.chunks = positive(k, v);
    } else if (k == "--warmup") {
      o.warmup = positive(k, v);
    } else if (k == "--ticks") {
      o.ticks = positive(k, v);
    } else if (k == "--profile") {
      o.profile_chunks = static_cast<int>(pointact::core::int_arg("pointact-bench", "--profile", v, 0, 100000));
    } else if (k == "--json") {
      o.json_path = v;
    } else if (k == "--markdown") {
      o.markdown_path = v;
    } else if (k == "--save-io") {
      o.save_dir = v;
    } else {
      bad("unknown option '" + k + "'");
    }
  }
  if (o.checkpoints.empty()) bad("--checkpoint is required");
  if ((prec_set && o.precisions.empty()) || (threads_set && o.threads.empty()) || (kv_set && o.kv.empty())) {
    bad("an empty list");
  }
  if (cmd == "head") return pointact::bench::run_head(o);
  if (cmd == "pipeline") return pointact::bench::run_pipeline(o);
  return pointact::bench::run_memory(o, argv[0]);
}
