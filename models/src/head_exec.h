// The two ways the heads walk their forward pass (described once per head as forward<Exec>()): RunExec
// performs every op, CostExec only counts what each linear and attention would do, so the benchmark
// floors cannot drift from what run() does. Plus for_rows, the row split of the element-wise passes.
#pragma once

#include <type_traits>

#include "linear.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/head_types.h"

namespace pointact::models {

struct RunExec {
  bool ok = true;  // every kernel call must accept its operands (all packed for one ISA)
  bool attention_ok = true;
  template <class F>
  void linear(const Linear&, double, F&& call) {
    ok &= call();
  }
  template <class F>
  void compute(F&& f) {
    f();
  }
  template <class F>
  void attention(double, double, F&& call) {
    attention_ok &= call();
  }
};

struct CostExec {
  HeadCost c;
  double width = 0;     // query heads × head_dim: the attention's MACs per query and key, for Q·Kᵀ and for P·V
  double kv_width = 0;  // KV heads × head_dim: floats of K (and of V) per key the attention reads
  template <class F>
  void linear(const Linear& l, double rows, F&&) {
    if (l.out <= 0) return;
    (l.kind == Kind::kW8A8 ? c.int8_macs : c.fp32_macs) += rows * l.in * l.out;
    // Each application streams the packed weights (far larger than the caches).
    c.weight_bytes += static_cast<double>(l.packed_bytes);
  }
  template <class F>
  void compute(F&&) {}
  template <class F>
  void attention(double queries, double keys, F&&) {
    c.fp32_macs += 2.0 * queries * keys * width;
    c.kv_bytes += 2.0 * keys * kv_width * sizeof(float);  // far larger than L2 across the layers: streamed
  }
};

// f(r0, r1) over rows [0, rows) split in contiguous parts, one per pool thread: the norms, modulations and
// residual adds between the linears are row-wise, so a split gives the same bits (they were 9 % of the
// GR00T chunk on 2 threads, serial on the calling thread).
template <class F>
void for_rows(kernels::ThreadPool* pool, int rows, F&& f) {
  struct Ctx {
    std::remove_reference_t<F>* f;
    int rows, parts;
  };
  const int threads = pool != nullptr ? pool->size() : 1;
  Ctx job{&f, rows, threads < rows ? threads : rows};
  kernels::parallel_run_on_each(
      pool,
      [](void* ctx, int part, int) {
        const Ctx& c = *static_cast<const Ctx*>(ctx);
        if (part >= c.parts) return;
        (*c.f)(c.rows * part / c.parts, c.rows * (part + 1) / c.parts);
      },
      &job);
}

}  // namespace pointact::models
