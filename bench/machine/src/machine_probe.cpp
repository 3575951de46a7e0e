#include "pointact/bench/machine_probe.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

#include "peak_loops.h"
#include "pointact/core/percentile.h"
#include "pointact/kernels/wgemm.h"

namespace pointact::bench {
namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct PeakJob {
  PeakFn fn;
  std::int64_t iterations;
  std::int64_t macs_per_iteration;
};

void peak_task(void* ctx, int /*task*/, int /*thread*/) {
  const auto* j = static_cast<const PeakJob*>(ctx);
  j->fn(j->iterations);
}

}  // namespace

namespace {

PeakResult time_loop(const PeakLoop& loop, kernels::ThreadPool& pool) {
  PeakJob job{loop.fn, 2'000'000, loop.macs_per_iteration};
  pool.run(pool.size(), peak_task, &job);  // warm up (clocks, page-in)
  double best = 0;
  for (int rep = 0; rep < 5; ++rep) {
    const double t0 = now_s();
    pool.run(pool.size(), peak_task, &job);
    const double dt = now_s() - t0;
    const double gmacs = static_cast<double>(job.iterations) * job.macs_per_iteration * pool.size() / dt / 1e9;
    best = gmacs > best ? gmacs : best;
  }
  return {best, loop.instruction};
}

}  // namespace

PeakResult measure_int8_peak(kernels::Isa isa, kernels::ThreadPool& pool) {
  const PeakLoop loop = peak_loop_for(isa);
  if (loop.fn == nullptr) return {0, "none (scalar)"};
  return time_loop(loop, pool);
}

PeakResult measure_fp32_peak(kernels::Isa isa, kernels::ThreadPool& pool) {
  const PeakLoop loop = fp32_loop_for(isa);
  if (loop.fn == nullptr) return {0, "none (scalar)"};
  return time_loop(loop, pool);
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  }
  std::ifstream dt("/sys/firmware/devicetree/base/model");
  std::string model;
  if (std::getline(dt, model, '\0') && !model.empty()) return model;
  return "unknown CPU";
}

int online_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set);
}

namespace {

using ReadFn = std::uint64_t (*)(const std::uint64_t*, std::size_t);

struct ReadJob {
  ReadFn fn;
  const std::uint64_t* data;
  std::size_t words_per_task;
  std::uint64_t sink[64];
};

void read_task(void* ctx, int task, int /*thread*/) {
  auto* j = static_cast<ReadJob*>(ctx);
  const std::uint64_t* p = j->data + j->words_per_task * static_cast<std::size_t>(task);
  j->sink[task % 64] = j->fn(p, j->words_per_task);
}

}  // namespace

ReadBandwidth measure_read_bandwidth(kernels::Isa isa, kernels::ThreadPool& pool, std::size_t bytes, int repeats) {
  const int tasks = pool.size();
  const std::size_t words = bytes / 8 / static_cast<std::size_t>(tasks) * tasks;
  auto* data = static_cast<std::uint64_t*>(std::aligned_alloc(64, words * 8));
  std::memset(data, 1, words * 8);
  ReadBandwidth r;
  const ReadFn fns[] = {read_sum, read_sum_4_streams, read_sum_nontemporal};
  for (int m = 0; m < 3; ++m) {
    ReadJob job{fns[m], data, words / tasks, {}};
    pool.run(tasks, read_task, &job);  // page-in, clocks
    for (int rep = 0; rep < repeats; ++rep) {
      const double t0 = now_s();
      pool.run(tasks, read_task, &job);
      const double gbs = static_cast<double>(words * 8) / (now_s() - t0) / 1e9;
      r.by_method_gbs[m] = gbs > r.by_method_gbs[m] ? gbs : r.by_method_gbs[m];
    }
  }
  // The weight-only GEMV reads the same buffer as its packed weights ([n / nr][k][nr] int8, n a multiple
  // of nr: exactly n·k bytes); their values do not change its time.
  const kernels::PackLayout layout = kernels::wgemm_layout(isa);
  {  // wgemm returns false (and the figure stays 0) where this build has no kernel for isa
    constexpr int kK = 2048;
    const int n = static_cast<int>(words * 8 / kK / static_cast<std::size_t>(layout.nr)) * layout.nr;
    std::vector<float> scale(static_cast<std::size_t>(n), 1.0f), y(static_cast<std::size_t>(n)), x(kK, 1.0f);
    kernels::PackedWWeights w;
    w.isa = isa;
    w.n = w.n_padded = n;
    w.k = kK;
    w.layout = layout;
    w.data = reinterpret_cast<const std::int8_t*>(data);
    w.scale = scale.data();
    const std::size_t gemv_bytes = static_cast<std::size_t>(n) * kK;
    if (kernels::wgemm(x.data(), 1, kK, w, y.data(), n, kernels::Activation::kNone, &pool)) {
      for (int rep = 0; rep < repeats; ++rep) {
        const double t0 = now_s();
        (void)kernels::wgemm(x.data(), 1, kK, w, y.data(), n, kernels::Activation::kNone, &pool);
        const double gbs = static_cast<double>(gemv_bytes) / (now_s() - t0) / 1e9;
        r.by_method_gbs[3] = gbs > r.by_method_gbs[3] ? gbs : r.by_method_gbs[3];
      }
    }
  }
  std::free(data);
  for (int m = 0; m < ReadBandwidth::kMethods; ++m) {
    if (r.by_method_gbs[m] > r.gbs) r.gbs = r.by_method_gbs[m], r.method = ReadBandwidth::kMethodNames[m];
  }
  return r;
}

namespace {

inline void spin_pause() {
#if defined(__x86_64__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  __asm__ volatile("yield");
#endif
}

struct HandoffJob {
  alignas(64) std::atomic<std::int64_t> token{0};
  std::int64_t round_trips = 0;
};

// Waits until `token` holds `want`. After many spins it yields, so two threads that cannot run at once (one
// CPU, a quota, a loaded machine) still make progress: the probe then reads slow, as such a handoff is.
void wait_for(const std::atomic<std::int64_t>& token, std::int64_t want) {
  for (int spins = 0; token.load(std::memory_order_acquire) != want; ++spins) {
    if (spins < (1 << 14)) {
      spin_pause();
    } else {
      sched_yield();
    }
  }
}

// Thread 0 writes odd tokens and waits for the next even one; thread 1 answers each odd token with the
// next even one. Other threads of the pool return at once.
void handoff_task(void* ctx, int task, int /*thread*/) {
  auto* j = static_cast<HandoffJob*>(ctx);
  if (task > 1) return;
  for (std::int64_t i = 0; i < j->round_trips; ++i) {
    const std::int64_t mine = 2 * i + (task == 0 ? 1 : 2);
    if (task == 0) {
      j->token.store(mine, std::memory_order_release);
      wait_for(j->token, mine + 1);
    } else {
      wait_for(j->token, mine - 1);
      j->token.store(mine, std::memory_order_release);
    }
  }
}

}  // namespace

double measure_core_to_core_ns(kernels::ThreadPool& pool, int round_trips, int repeats) {
  if (pool.size() < 2 || round_trips < 1 || repeats < 1) return 0;
  std::vector<double> one_way_ns;
  for (int rep = 0; rep <= repeats; ++rep) {
    HandoffJob job;
    job.round_trips = rep == 0 ? 200 : round_trips;  // the first run warms up (both threads awake, the line mapped)
    const double t0 = now_s();
    pool.run_on_each(handoff_task, &job);
    const double s = now_s() - t0;
    if (rep > 0) one_way_ns.push_back(s / static_cast<double>(2 * job.round_trips) * 1e9);
  }
  return core::percentile_in_place(one_way_ns.data(), one_way_ns.size(), 50);
}

}  // namespace pointact::bench
