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

// The work of one linear applied to `rows` rows, and of one attention, added to *c: how cost() and the
// profile count it (one definition, so a profile's parts add up to cost()).
inline void add_linear_cost(const Linear& l, double rows, HeadCost* c) {
  if (l.out <= 0) return;
  (l.kind == Kind::kW8A8 ? c->int8_macs : c->fp32_macs) += rows * l.in * l.out;
  // Each application streams the packed weights (far larger than the caches).
  c->weight_bytes += static_cast<double>(l.packed_bytes);
}
// width: query heads × head_dim, the MACs per query and key for Q·Kᵀ and for P·V; kv_width: KV heads ×
// head_dim, the floats of K (and of V) per key read.
inline void add_attention_cost(double queries, double keys, double width, double kv_width, HeadCost* c) {
  c->fp32_macs += 2.0 * queries * keys * width;
  c->kv_bytes += 2.0 * keys * kv_width * sizeof(float);  // far larger than L2 across the layers: streamed
}

struct CostExec {
  HeadCost c;
  double width = 0, kv_width = 0;  // as add_attention_cost's
  template <class F>
  void linear(const Linear& l, double rows, F&&) {
    add_linear_cost(l, rows, &c);
  }
  template <class F>
  void compute(F&&) {}
  template <class F>
  void attention(double queries, double keys, F&&) {
    add_attention_cost(queries, keys, width, kv_width, &c);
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
