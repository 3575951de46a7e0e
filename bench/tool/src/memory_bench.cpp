// pointact-bench memory: resident memory per configuration against the head's own plan (packed weights +
// activation arena). Each configuration loads in a fresh child process, so one config's freed pages do
// not hide in the next one's numbers.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "commands.h"
#include "head_inputs.h"
#include "pointact/bench/machine_probe.h"
#include "pointact/core/json_writer.h"
#include "pointact/kernels/isa.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/gr00t_head.h"
#include "report_io.h"

namespace pointact::bench {
namespace {

struct Rss {
  double anon_mb = 0, file_mb = 0, hwm_mb = 0;
};

Rss read_rss() {
  Rss r;
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    double kb = 0;
    if (key == "RssAnon:" && f >> kb) {
      r.anon_mb = kb / 1024.0 * 1.048576;  // kB (KiB) → MB (1e6)
    } else if (key == "RssFile:" && f >> kb) {
      r.file_mb = kb / 1024.0 * 1.048576;
    } else if (key == "VmHWM:" && f >> kb) {
      r.hwm_mb = kb / 1024.0 * 1.048576;
    }
    f.ignore(1 << 12, '\n');
  }
  return r;
}

// Child: loads one configuration, runs two chunks, and prints one JSON object on `fd`.
int measure_one(const std::string& ck, int embodiment, const std::string& prec, int threads, int vl_tokens, int fd) {
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  const Rss before = read_rss();
  std::string err;
  auto head = models::Gr00tHead::load(ck, embodiment, isa.isa, vl_tokens, threads, &err,
                                      prec == "int8" ? models::Precision::kInt8 : models::Precision::kFp32);
  if (!head) {
    std::fprintf(stderr, "pointact-bench memory: %s\n", err.c_str());
    return 1;
  }
  const Rss loaded = read_rss();
  const HeadInputs in = make_head_inputs(head->dims(), vl_tokens, 7);
  std::vector<float> chunk(static_cast<std::size_t>(head->dims().horizon) * head->dims().action_dim);
  kernels::ThreadPool pool(threads);
  for (int i = 0; i < 2; ++i) {
    if (const Status st = head->run(in.view(1), chunk.data(), &pool); !st.is_ok()) {
      std::fprintf(stderr, "pointact-bench memory: %s\n", st.message());
      return 1;
    }
  }
  const Rss ran = read_rss();
  const double weights_mb = head->weight_bytes() / 1e6, arena_mb = head->activation_bytes() / 1e6;
  const double inputs_mb = (in.vl.size() + in.noise.size() + in.state.size() + chunk.size()) * 4 / 1e6;
  const double plan_mb = weights_mb + arena_mb;
  const double grown_mb = ran.anon_mb - before.anon_mb - inputs_mb;
  core::JsonWriter w;
  w.begin_object();
  w.str("checkpoint", ck).integer("horizon", head->dims().horizon).integer("vl_tokens", vl_tokens);
  w.str("precision", prec).integer("threads", threads);
  w.num("weights_mb", weights_mb).num("arena_mb", arena_mb).num("plan_mb", plan_mb);
  w.num("rss_anon_before_mb", before.anon_mb).num("rss_anon_loaded_mb", loaded.anon_mb);
  w.num("rss_anon_after_run_mb", ran.anon_mb).num("rss_file_after_run_mb", ran.file_mb);
  w.num("peak_rss_mb", ran.hwm_mb).num("bench_inputs_mb", inputs_mb);
  w.num("resident_growth_mb", grown_mb).num("growth_over_plan", grown_mb / plan_mb);
  w.num("run_growth_mb", ran.anon_mb - loaded.anon_mb);
  w.end_object();
  const std::string s = w.text();
  std::fprintf(
      stderr,
      "memory: H %d, %s, %d thread(s): plan %.1f MB (weights %.1f + arena %.2f); resident growth %.1f MB (%.3f of "
      "plan), growth during run %.2f MB, peak RSS %.0f MB\n",
      head->dims().horizon, prec.c_str(), threads, plan_mb, weights_mb, arena_mb, grown_mb, grown_mb / plan_mb,
      ran.anon_mb - loaded.anon_mb, ran.hwm_mb);
  return write(fd, s.data(), s.size()) == static_cast<ssize_t>(s.size()) ? 0 : 1;
}

}  // namespace

int run_memory(const Options& o, const char* /*argv0*/) {
  if (const kernels::IsaChoice isa = kernels::choose_isa_from_env(); isa.error != nullptr) {
    std::fprintf(stderr, "pointact-bench: %s\n", isa.error);
    return 2;
  }
  std::string rows;
  std::string md =
      "| horizon | precision | threads | plan MB (weights + arena) | resident growth MB | growth / plan | "
      "growth during run MB | peak RSS MB |\n|---|---|---|---|---|---|---|---|\n";
  for (const std::string& ck : o.checkpoints) {
    for (const std::string& prec : o.precisions) {
      for (const int t : o.threads) {
        int fds[2];
        if (pipe(fds) != 0) {
          std::perror("pointact-bench memory: pipe");
          return 1;
        }
        std::fflush(nullptr);
        const pid_t pid = fork();
        if (pid == 0) {
          close(fds[0]);
          _exit(measure_one(ck, o.embodiment, prec, t, o.vl_tokens, fds[1]));
        }
        close(fds[1]);
        std::string out;
        char buf[4096];
        ssize_t n;
        while ((n = read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
        close(fds[0]);
        int status = 0;
        waitpid(pid, &status, 0);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || out.empty()) {
          std::fprintf(stderr, "pointact-bench memory: the measurement of %s (%s, %d threads) failed\n", ck.c_str(),
                       prec.c_str(), t);
          return 1;
        }
        rows += (rows.empty() ? "" : ",\n") + out;
        // The markdown line from the child's figures.
        auto field = [&out](const char* key) {
          const std::size_t p = out.find(std::string("\"") + key + "\": ");
          return p == std::string::npos ? 0.0 : std::atof(out.c_str() + p + std::strlen(key) + 4);
        };
        char b[256];
        std::snprintf(b, sizeof b, "| %d | %s | %d | %.1f (%.1f + %.2f) | %.1f | %.3f | %.2f | %.0f |\n",
                      static_cast<int>(field("horizon")), prec.c_str(), t, field("plan_mb"), field("weights_mb"),
                      field("arena_mb"), field("resident_growth_mb"), field("growth_over_plan"), field("run_growth_mb"),
                      field("peak_rss_mb"));
        md += b;
      }
    }
  }
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  core::JsonWriter m;
  m.begin_object();
  m.str("cpu", cpu_model()).integer("cpus", online_cpus()).str("isa", kernels::isa_name(isa.isa));
  m.end_object();
  const std::string json =
      "{\n\"report\": \"pointact-bench memory\",\n\"machine\": " + m.text() + ",\n\"memory\": [\n" + rows + "\n]\n}\n";
  return write_reports("memory", o, json, md) ? 0 : 1;
}

}  // namespace pointact::bench
