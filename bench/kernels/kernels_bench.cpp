// bench/kernels: the head's GEMM shapes on pointact's kernels next to, in the same run, the machine's
// measured int8 peak and DRAM read bandwidth, oneDNN's int8 matmul and Eigen's fp32 GEMM.
// Google Benchmark JSON via --benchmark_out=FILE; a markdown table via --markdown=FILE.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <Eigen/Core>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <oneapi/dnnl/dnnl.hpp>
#include <random>
#include <string>
#include <vector>

#include "pointact/bench/machine_probe.h"
#include "pointact/kernels/isa.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/wgemm.h"

namespace {

using namespace pointact;

struct Shape {
  int k, n;
};
// (K, N) of the GR00T N1.6 head's linears (gr00t-n1.6-action-head.md): attention projections, FFN up
// and down, VL-width cross-attention K/V, AdaLN-sized.
const Shape kShapes[] = {{1536, 1536}, {1536, 6144}, {6144, 1536}, {2048, 1536}, {1536, 3072}};
const int kMs[] = {1, 17, 51};
const int kThreads[] = {1, 2};

struct Aligned {
  explicit Aligned(std::size_t bytes) : p(std::aligned_alloc(64, (bytes + 63) / 64 * 64 + 64)) {
    std::memset(p, 0, (bytes + 63) / 64 * 64 + 64);
  }
  ~Aligned() { std::free(p); }
  void* p;
};

std::vector<std::int8_t> random_s8(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(-127, 127);
  std::vector<std::int8_t> v(n);
  for (auto& x : v) x = static_cast<std::int8_t>(d(rng));
  return v;
}
std::vector<float> random_f32(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0, 1);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

kernels::Isa g_isa;

void set_ops_counter(benchmark::State& st, double macs) {
  st.counters["GOPS"] = benchmark::Counter(2.0 * macs / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

void bm_qgemm(benchmark::State& st, int m, Shape s, int threads, bool include_quantize) {
  kernels::ThreadPool pool(threads);
  const auto w = random_s8(static_cast<std::size_t>(s.n) * s.k, 1);
  const auto scale = std::vector<float>(s.n, 0.01f);
  const auto x = random_f32(static_cast<std::size_t>(m) * s.k, 2);
  Aligned packed(kernels::packed_qweights_bytes(g_isa, s.n, s.k));
  const kernels::PackedQWeights pw = kernels::pack_qweights(g_isa, w.data(), scale.data(), nullptr, s.n, s.k, packed.p);
  Aligned ws(kernels::qlinear_workspace_bytes(m, s.k, threads));
  std::vector<float> y(static_cast<std::size_t>(m) * s.n);
  const kernels::QActivations a = kernels::quantize_rows(g_isa, x.data(), m, s.k, s.k, ws.p);
  void* scratch = static_cast<unsigned char*>(ws.p) + kernels::qactivations_bytes(m, s.k);
  for (auto _ : st) {
    if (include_quantize) {
      kernels::qlinear(x.data(), m, s.k, pw, y.data(), s.n, kernels::Activation::kNone, ws.p, &pool);
    } else {
      kernels::qgemm(a, pw, y.data(), s.n, kernels::Activation::kNone, scratch, &pool);
    }
    benchmark::DoNotOptimize(y.data());
  }
  set_ops_counter(st, static_cast<double>(m) * s.n * s.k);
}

void bm_onednn(benchmark::State& st, int m, Shape s, int threads) {
  omp_set_num_threads(threads);
  using dt = dnnl::memory::data_type;
  using tag = dnnl::memory::format_tag;
  dnnl::engine eng(dnnl::engine::kind::cpu, 0);
  dnnl::stream strm(eng);
  const dnnl::memory::desc a_md({m, s.k}, dt::s8, tag::ab);
  const dnnl::memory::desc w_any({s.k, s.n}, dt::s8, tag::any);
  const dnnl::memory::desc c_md({m, s.n}, dt::f32, tag::ab);
  dnnl::primitive_attr attr;
  attr.set_output_scales(1 << 1, std::vector<float>(s.n, 0.01f));  // per output channel, as ours
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a_md, w_any, c_md), attr, eng);
  auto a = random_s8(static_cast<std::size_t>(m) * s.k, 2);
  auto w = random_s8(static_cast<std::size_t>(s.n) * s.k, 1);
  dnnl::memory a_mem(a_md, eng, a.data());
  dnnl::memory w_plain({{s.k, s.n}, dt::s8, tag::ba}, eng, w.data());  // canonical [out, in]
  dnnl::memory w_mem(pd.weights_desc(), eng);
  dnnl::reorder(w_plain, w_mem).execute(strm, w_plain, w_mem);  // packing, outside the timing
  dnnl::memory c_mem(c_md, eng);
  const dnnl::matmul prim(pd);
  const std::unordered_map<int, dnnl::memory> args = {
      {DNNL_ARG_SRC, a_mem}, {DNNL_ARG_WEIGHTS, w_mem}, {DNNL_ARG_DST, c_mem}};
  for (auto _ : st) {
    prim.execute(strm, args);
    strm.wait();
  }
  set_ops_counter(st, static_cast<double>(m) * s.n * s.k);
}

void bm_eigen(benchmark::State& st, int m, Shape s, int threads) {
  Eigen::setNbThreads(threads);
  const auto xv = random_f32(static_cast<std::size_t>(m) * s.k, 2);
  const auto wv = random_f32(static_cast<std::size_t>(s.n) * s.k, 1);
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> x(xv.data(), m, s.k);
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> w(wv.data(), s.n, s.k);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> y(m, s.n);
  for (auto _ : st) {
    y.noalias() = x * w.transpose();
    benchmark::DoNotOptimize(y.data());
  }
  set_ops_counter(st, static_cast<double>(m) * s.n * s.k);
}

// M = 1 weight-only GEMV cycling through copies whose total is many times any last-level cache, so every
// call streams its weights from DRAM. 75 MB was not enough for the AMD EPYC of bench/README (32 MiB L3):
// with the 4 × 64 weight-only tile it read 112 GB/s on 2 threads, part of it from the L3.
void bm_wgemv_dram(benchmark::State& st, Shape s, int threads) {
  constexpr int kCopies = 32;  // 32 × 9.4 MB (6144 × 1536) = 302 MB
  kernels::ThreadPool pool(threads);
  const auto w = random_s8(static_cast<std::size_t>(s.n) * s.k, 1);
  const std::vector<float> scale(s.n, 0.01f);
  std::vector<std::unique_ptr<Aligned>> bufs;
  std::vector<kernels::PackedWWeights> packed;
  for (int c = 0; c < kCopies; ++c) {
    bufs.push_back(std::make_unique<Aligned>(kernels::packed_wweights_bytes(g_isa, s.n, s.k)));
    packed.push_back(kernels::pack_wweights(g_isa, w.data(), scale.data(), nullptr, s.n, s.k, bufs.back()->p));
  }
  const auto x = random_f32(s.k, 2);
  std::vector<float> y(s.n);
  int next = 0;
  for (auto _ : st) {
    kernels::wgemm(x.data(), 1, s.k, packed[next], y.data(), s.n, kernels::Activation::kNone, &pool);
    next = (next + 1) % kCopies;
    benchmark::DoNotOptimize(y.data());
  }
  st.counters["GBps"] =
      benchmark::Counter(static_cast<double>(s.n) * s.k / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

struct Result {
  double gops = 0, gbps = 0;
};
std::map<std::string, Result> g_results;

class CaptureReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      Result res;
      if (auto it = r.counters.find("GOPS"); it != r.counters.end()) res.gops = it->second.value;
      if (auto it = r.counters.find("GBps"); it != r.counters.end()) res.gbps = it->second.value;
      std::string name = r.benchmark_name();
      const std::string suffix = "/real_time";
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        name.resize(name.size() - suffix.size());
      }
      g_results[name] = res;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

std::string key(const char* impl, int m, Shape s, int t, int round = 0) {
  return std::string(impl) + "/M" + std::to_string(m) + "_K" + std::to_string(s.k) + "_N" + std::to_string(s.n) +
         "/threads:" + std::to_string(t) + (round > 0 ? "/round:" + std::to_string(round) : "");
}

// The best of the interleaved rounds: on a shared 2-vCPU machine other tenants only ever slow a run down,
// so the fastest round is each implementation's own figure, and both get the same number of tries.
Result best_of(const char* impl, int m, Shape s, int t, int rounds) {
  Result best;
  for (int r = 1; r <= rounds; ++r) {
    const Result x = g_results[key(impl, m, s, t, r)];
    if (x.gops > best.gops) best.gops = x.gops;
    if (x.gbps > best.gbps) best.gbps = x.gbps;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string markdown_path;
  int rounds = 3;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--markdown=", 11) == 0) {
      markdown_path = argv[i] + 11;
    } else if (std::strncmp(argv[i], "--rounds=", 9) == 0) {
      rounds = std::atoi(argv[i] + 9);
      if (rounds < 1 || rounds > 20) {
        std::fprintf(stderr, "kernels_bench: --rounds wants 1 to 20, not '%s'\n", argv[i] + 9);
        return 2;
      }
    } else {
      args.push_back(argv[i]);
    }
  }
  int nargs = static_cast<int>(args.size());
  benchmark::Initialize(&nargs, args.data());

  const kernels::IsaChoice choice = kernels::choose_isa_from_env();
  if (choice.error != nullptr) {
    std::fprintf(stderr, "kernels_bench: %s\n", choice.error);
    return 2;
  }
  g_isa = choice.isa;

  // Machine figures, measured now, in this process.
  double peak_gops[3] = {}, bw_gbs[3] = {}, bw_before_gbs[3] = {}, bw_after_gbs[3] = {};
  double handoff_before_ns = 0, handoff_after_ns = 0;  // 2 threads: where the vCPUs sit (machine_probe.h)
  std::string bw_method[3];
  const char* peak_instr = "";
  for (int t : kThreads) {
    kernels::ThreadPool pool(t);
    const bench::PeakResult p = bench::measure_int8_peak(g_isa, pool);
    peak_gops[t] = 2 * p.gmacs;
    peak_instr = p.instruction;
    const bench::ReadBandwidth bw = bench::measure_read_bandwidth(g_isa, pool, std::size_t{1} << 30, 3);
    bw_gbs[t] = bw.gbs;
    bw_method[t] = bw.method;
    std::printf("machine: %d thread(s): int8 peak %.0f GOPS (%s), DRAM read %.1f GB/s (%s)\n", t, peak_gops[t],
                p.instruction, bw_gbs[t], bw.method);
    benchmark::AddCustomContext("int8_peak_gops_" + std::to_string(t) + "t", std::to_string(peak_gops[t]));
    benchmark::AddCustomContext("dram_read_gbs_probe_before_" + std::to_string(t) + "t", std::to_string(bw_gbs[t]));
    if (t == 2) {
      handoff_before_ns = bench::measure_core_to_core_ns(pool);
      std::printf("machine: 2 threads: core-to-core handoff %.0f ns\n", handoff_before_ns);
      benchmark::AddCustomContext("core_to_core_ns_before", std::to_string(handoff_before_ns));
    }
  }
  benchmark::AddCustomContext("isa", kernels::isa_name(g_isa));
  benchmark::AddCustomContext("int8_peak_instruction", peak_instr);

  // pointact and oneDNN alternate shape by shape, round after round (A B A B …), so a slow stretch of the
  // shared machine hits both; Eigen (no target, 20–50× slower) runs once.
  for (int r = 1; r <= rounds; ++r) {
    for (int t : kThreads) {
      for (Shape s : kShapes) {
        for (int m : kMs) {
          benchmark::RegisterBenchmark(key("pointact_qgemm", m, s, t, r).c_str(), bm_qgemm, m, s, t, false)
              ->Unit(benchmark::kMicrosecond)
              ->UseRealTime();
          benchmark::RegisterBenchmark(key("onednn_s8", m, s, t, r).c_str(), bm_onednn, m, s, t)
              ->Unit(benchmark::kMicrosecond)
              ->UseRealTime();
          benchmark::RegisterBenchmark(key("pointact_qlinear", m, s, t, r).c_str(), bm_qgemm, m, s, t, true)
              ->Unit(benchmark::kMicrosecond)
              ->UseRealTime();
          if (r == 1) {
            benchmark::RegisterBenchmark(key("eigen_f32", m, s, t, r).c_str(), bm_eigen, m, s, t)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
          }
        }
      }
      benchmark::RegisterBenchmark(key("pointact_wgemv_dram", 1, {6144, 1536}, t, r).c_str(), bm_wgemv_dram,
                                   Shape{6144, 1536}, t)
          ->Unit(benchmark::kMicrosecond)
          ->UseRealTime();
    }
  }
  CaptureReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // DRAM read is the best of the probe before and after the kernels, and never below what a kernel of
  // this run streamed (the GEMV reading 133 % of a probe that under-read is how this rule came about).
  for (int t : kThreads) {
    kernels::ThreadPool pool(t);
    const bench::ReadBandwidth after = bench::measure_read_bandwidth(g_isa, pool, std::size_t{1} << 30, 3);
    bw_before_gbs[t] = bw_gbs[t];
    bw_after_gbs[t] = after.gbs;
    if (after.gbs > bw_gbs[t]) bw_gbs[t] = after.gbs, bw_method[t] = std::string(after.method) + " (after)";
    const Result g = best_of("pointact_wgemv_dram", 1, {6144, 1536}, t, rounds);
    if (g.gbps > bw_gbs[t]) bw_gbs[t] = g.gbps, bw_method[t] = "the GEMV benchmark itself";
    std::printf("machine: %d thread(s): DRAM read %.1f GB/s before, %.1f after, used %.1f (%s)\n", t, bw_before_gbs[t],
                bw_after_gbs[t], bw_gbs[t], bw_method[t].c_str());
    if (t == 2) {
      handoff_after_ns = bench::measure_core_to_core_ns(pool);
      std::printf("machine: 2 threads: core-to-core handoff %.0f ns before, %.0f after\n", handoff_before_ns,
                  handoff_after_ns);
    }
  }

  if (!markdown_path.empty()) {
    std::FILE* f = std::fopen(markdown_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "kernels_bench: cannot write %s\n", markdown_path.c_str());
      return 1;
    }
    std::fprintf(f,
                 "ISA %s. Measured in this run: int8 peak %.0f GOPS (1 thread) / %.0f GOPS (2 threads) with %s; "
                 "DRAM read %.1f / %.1f GB/s (best of four access patterns, probed before (%.1f / %.1f) and after "
                 "(%.1f / %.1f) the kernels, never below a kernel's own: %s / %s). GOPS = 2 × MAC/s. Each "
                 "figure is the best of %d rounds, pointact and oneDNN alternating shape by shape. A cache line's "
                 "handoff between the two threads: %.0f ns before, %.0f after (bench/README.md: where the threads "
                 "sit).\n\n",
                 kernels::isa_name(g_isa), peak_gops[1], peak_gops[2], peak_instr, bw_gbs[1], bw_gbs[2],
                 bw_before_gbs[1], bw_before_gbs[2], bw_after_gbs[1], bw_after_gbs[2], bw_method[1].c_str(),
                 bw_method[2].c_str(), rounds, handoff_before_ns, handoff_after_ns);
    std::fprintf(
        f,
        "| M | K | N | threads | pointact qgemm GOPS | %% of int8 peak | pointact incl. quantise | "
        "oneDNN s8 GOPS | pointact / oneDNN | Eigen fp32 GFLOPS |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (int t : kThreads) {
      for (Shape s : kShapes) {
        for (int m : kMs) {
          const Result q = best_of("pointact_qgemm", m, s, t, rounds);
          const Result ql = best_of("pointact_qlinear", m, s, t, rounds);
          const Result o = best_of("onednn_s8", m, s, t, rounds);
          const Result e = best_of("eigen_f32", m, s, t, 1);
          if (q.gops == 0) continue;  // filtered out
          std::fprintf(f, "| %d | %d | %d | %d | %.0f | %.0f %% | %.0f | %.0f | %.2f | %.0f |\n", m, s.k, s.n, t,
                       q.gops, peak_gops[t] > 0 ? 100 * q.gops / peak_gops[t] : 0.0, ql.gops, o.gops,
                       o.gops > 0 ? q.gops / o.gops : 0.0, e.gops);
        }
      }
    }
    std::fprintf(f,
                 "\n| M = 1 weight-only GEMV, K × N, weights cycled through 302 MB | threads | weight GB/s | "
                 "%% of DRAM read (at most 100 %%: the DRAM figure is never below it) |\n|---|---|---|---|\n");
    for (int t : kThreads) {
      const Result g = best_of("pointact_wgemv_dram", 1, {6144, 1536}, t, rounds);
      if (g.gbps == 0) continue;
      std::fprintf(f, "| 6144 × 1536 | %d | %.1f | %.0f %% |\n", t, g.gbps,
                   bw_gbs[t] > 0 ? 100 * g.gbps / bw_gbs[t] : 0.0);
    }
    std::fclose(f);
    std::printf("wrote %s\n", markdown_path.c_str());
  }
  return 0;
}
