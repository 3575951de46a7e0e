// Measures the two machine figures every kernel number is judged against, in the same process as the
// kernels: the int8 multiply-accumulate peak (a dependency-free VNNI / sdot loop) and DRAM read bandwidth.
#pragma once

#include <string>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::bench {

struct PeakResult {
  double gmacs = 0;         ///< int8 multiply-accumulates per second, all threads, ×1e9
  const char* instruction;  ///< what was timed
};

/// int8 MAC/s of the best dot-product instruction `isa` offers, on every thread of `pool`.
PeakResult measure_int8_peak(kernels::Isa isa, kernels::ThreadPool& pool);

/// fp32 fused multiply-add/s of `isa`'s widest vector FMA on every thread of `pool` (×1e9; 1 FMA lane = 1 MAC).
PeakResult measure_fp32_peak(kernels::Isa isa, kernels::ThreadPool& pool);

/// CPU model line (/proc/cpuinfo "model name", or the device-tree model on boards without one) and the
/// number of CPUs this process may run on.
std::string cpu_model();
int online_cpus();

/// DRAM read bandwidth in GB/s (1e9 bytes/s), reading `bytes` (well above the last-level cache) split
/// across the pool's threads, by every access pattern below, best of `repeats` each. A single pattern
/// under-reads on some machines (one plain stream read 36–69 GB/s across runs here while the weight-only
/// GEMV streamed 47 GB/s), and an under-read flatters every memory-bound floor: the probe is the best.
struct ReadBandwidth {
  static constexpr int kMethods = 4;
  static constexpr const char* kMethodNames[kMethods] = {"streaming loads", "4 prefetched streams",
                                                         "non-temporal hint loads", "weight-only GEMV (M = 1)"};
  double by_method_gbs[kMethods] = {};
  double gbs = 0;           ///< the best of them
  const char* method = "";  ///< which one it was
};
ReadBandwidth measure_read_bandwidth(kernels::Isa isa, kernels::ThreadPool& pool, std::size_t bytes, int repeats);

/// One cache line handed between the pool's threads 0 and 1 and back `round_trips` times (after a short
/// warm-up), `repeats` times: the one-way latency in ns, the median (nearest rank) of the repeats; 0 on a
/// pool of one thread. Every 2-thread GEMM that quantises its input moves the rows between the threads'
/// caches at this cost per line; what it reads where the threads share a cache cluster and where they sit on
/// different chiplets is in bench/README.md ("Where the threads sit").
double measure_core_to_core_ns(kernels::ThreadPool& pool, int round_trips = 20000, int repeats = 4);

}  // namespace pointact::bench
