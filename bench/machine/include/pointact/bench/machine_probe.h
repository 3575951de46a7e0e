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

/// Read bandwidth in GB/s (1e9 bytes/s) streaming `bytes` (well above the last-level cache), split
/// across the pool's threads; best of `repeats`.
double measure_read_bandwidth_gbs(kernels::ThreadPool& pool, std::size_t bytes, int repeats);

}  // namespace pointact::bench
