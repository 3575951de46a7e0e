// Internal: the micro-kernel signatures every ISA file implements, and the per-ISA tables the drivers
// read. A micro-kernel computes one tile of at most `mr` rows by one packed panel of `nr` columns over a
// range of k and adds (or stores) it into an accumulator tile; drivers own blocking, threads, epilogue.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "pointact/kernels/attention.h"
#include "pointact/kernels/isa.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::kernels::internal {

/// int8: acc[r][c] (+)= Σ_{k in block} a[r][k] · w[c][k], a rows `lda` bytes apart (u8 or s8 per ISA),
/// w = the panel at the block's first k (k_steps steps of kr), acc rows `ldacc` int32 apart. The driver
/// always passes ldacc = nr (its panel scratch), and the AVX-512 VNNI tile relies on it (constant offsets).
/// [pf, pf_end): weight bytes of a later block to prefetch while the tile runs, spread over its k steps
/// (may be empty; kernels without software prefetch ignore it).
using QTileFn = void (*)(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc,
                         int ldacc, bool accumulate, const std::int8_t* pf, const std::int8_t* pf_end);
/// int8 activations: x[m][ldx] fp32 → data[m][k_padded], scale[m]. Writes q + 128 when offset_u8.
using QuantizeFn = void (*)(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale);
/// The quantiser's two steps apart, for rows quantised by column ranges on several threads (the same
/// bytes: a max is exact in any order). amax[r] = max |x[r][0..k)| (a NaN never wins; 0 if none).
using RowAbsMaxFn = void (*)(const float* x, int m, int k, int ldx, float* amax);
/// data[r][0..k) (rows ldq bytes apart) from x[r][0..k) with the whole row's amax[r]; no padding, no scale.
using QuantizeSliceFn = void (*)(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq);
/// weight-only: acc[r][c] (+)= Σ x[r][k] · float(w[k][c]) for the panel's k range.
using WTileFn = void (*)(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                         bool accumulate);
/// fp32: acc[r][c] (+)= Σ x[r][k] · w[k][c].
using STileFn = void (*)(const float* x, int ldx, int m, const float* w, int k_count, float* acc, int ldacc,
                         bool accumulate);

struct QKernel {
  int mr;
  PackLayout layout;
  bool offset_u8;
  QTileFn tile;
  QuantizeFn quantize;
  RowAbsMaxFn row_abs_max;
  QuantizeSliceFn quantize_slice;
};
struct WKernel {
  int mr;
  PackLayout layout;
  WTileFn tile;
};
struct SKernel {
  int mr;
  PackLayout layout;
  STileFn tile;
};

/// The attention scratch pads its score rows to this many keys.
inline constexpr int kAttnKeyBlock = 64;
/// Keys per block of the transposed K ([head_dim][32] per block, contiguous) and of the score loop.
inline constexpr int kAttnKtBlock = 32;

/// Element-wise activation in place (the GEMM epilogues' last step).
using ActivateFn = void (*)(Activation act, float* x, std::size_t n);
struct AttentionJob {
  const AttentionShape* shape;
  const float *q, *k, *v;
  const std::uint8_t* mask;
  float scale;
  float* out;
  float* scratch;
  std::size_t scratch_stride;  ///< floats per thread
  int group = 1;               ///< query heads per KV head
  int parts = 1;               ///< tasks per KV head (its group's rows split in contiguous parts)
  const float* kt = nullptr;   ///< K given transposed by the caller (attention_kt), else built per task
  int kt_blocks = 0;           ///< blocks of 32 keys per KV head in kt
};
/// A part of one KV head's attention (a ThreadPool task: ctx is an AttentionJob, task = g · parts + part).
using AttentionHeadFn = void (*)(void* ctx, int task, int thread);
/// One panel of qgemm's int32 accumulators to floats, row by row: y[r][c] = float(acc[r][c] − 128 · col_sum[c])
/// · row_scale[r] · col_scale[c] (+ bias[c]), then the activation.
struct QPanelOut {
  const std::int32_t* acc;
  int acc_stride;  ///< int32 between accumulator rows
  int rows, cols;
  const std::int32_t* col_sum;  ///< the columns' Σw, or nullptr for activations without the +128 offset
  const float* row_scale;
  const float* col_scale;
  const float* bias;  ///< or nullptr
  Activation act;
  float* y;
  int ld_y;
};
using QEpilogueFn = void (*)(const QPanelOut& out);
/// kernels::layer_norm and kernels::rms_norm (ops.h).
using LayerNormFn = void (*)(const float* x, int m, int n, int ldx, const float* gamma, const float* beta, float eps,
                             float* y, int ldy);
using RmsNormFn = void (*)(const float* x, int m, int n, int ldx, float eps, float* y, int ldy);
struct ElementwiseKernel {
  ActivateFn activate;
  AttentionHeadFn attention_head;
  QEpilogueFn q_epilogue;
  LayerNormFn layer_norm;
  RmsNormFn rms_norm;
};
/// Never nullptr: ISA levels without their own build (and kScalar) use the portable compilation, which
/// gives the same bits.
const ElementwiseKernel* ekernel(Isa isa);

/// nullptr when `isa` is not compiled for this architecture.
const QKernel* qkernel(Isa isa);
const WKernel* wkernel(Isa isa);
const SKernel* skernel(Isa isa);

/// The largest nr and mr of any kernel (scratch sizing).
inline constexpr int kMaxNr = 64;
inline constexpr int kMaxMr = 16;
/// k per cache block: the panel slice (256 × 64 = 16 KiB on AVX-512) and the activation rows' slice (≤ 64 × 256 =
/// 16 KiB) stay in L1 together across the row tiles, beside the next slice being prefetched (48 KiB in all:
/// the Xeon of bench/README has 48 KiB of L1d; on 32 KiB cores part of it waits in L2). 512 measured slower
/// at M = 51 with the earlier 12 × 32 kernel, 128 no faster with the 6 × 64 one.
inline constexpr int kQKBlock = 256;
inline constexpr int kSKBlock = 256;

/// One spin-wait step (the pool's idle workers, a job's barrier).
static inline void cpu_relax() {
#if defined(__x86_64__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  __asm__ volatile("yield");
#endif
}

/// Requests [begin, end) into this core's L2 (read, kept), one line per 64 bytes, without waiting for any.
static inline void prefetch_l2(const void* begin, const void* end) {
  for (const char* p = static_cast<const char*>(begin); p < static_cast<const char*>(end); p += 64) {
    __builtin_prefetch(p, 0, 2);
  }
}

static inline std::size_t align_up(std::size_t v) { return (v + 63) / 64 * 64; }  ///< packed sections are 64-aligned

/// Bytes from one thread's scratch region to the next, for regions of `bytes`: whole 4 KiB pages plus one,
/// so at least 4 KiB lie between two threads' regions and they never share a page, wherever the buffer
/// starts. Side by side, each core's hardware prefetchers pulled in lines the other core was writing, which
/// then crossed between the cores on every write. On the AMD EPYC of bench/README (two vCPUs on two
/// chiplets) qgemm on 2 threads took 163 → 148 µs at M = 51, K = N = 1536 and 54 → 51 µs at M = 17. In a
/// harness moving only the second thread's region, at M = 51 a gap of 256 bytes did nothing, 2 KiB half of
/// it and 8 KiB or separate pages all of it; at M = 17, 512 bytes nearly all of it.
static inline std::size_t thread_stride_bytes(std::size_t bytes) {
  constexpr std::size_t kPage = 4096;
  return (bytes + 2 * kPage - 1) / kPage * kPage;
}
static inline int round_up(int v, int to) { return (v + to - 1) / to * to; }

/// Two threads meeting in the middle of `panels` (qgemm's q_pair_task, qffn's w1): each first runs the outer
/// three quarters of its half unclaimed (thread 0 from panel 0 upwards, thread 1 from the start of its top
/// part upwards), then both claim the middle quarter one panel at a time with one atomic add, thread 0
/// upwards and thread 1 downwards, until every panel is taken. Each thread's panels stay one contiguous
/// range. On a shared host one vCPU is often slower for a while; with fixed halves the other waited for it
/// at the end of every GEMM (measurements in qgemm.cpp). The count sits on a line of its own.
struct alignas(64) PanelPair {
  explicit PanelPair(int n) : panels(n), fixed(n / 2 - n / 8), taken(2 * fixed) {}
  int panels, fixed;       // fixed: each thread's unclaimed panels
  std::atomic<int> taken;  // panels done or claimed
};

/// Thread t's (0 or 1) share of `pair`: run(panel, next) for each of its panels, `next` being the panel it
/// runs after that one (to prefetch; it may be the other thread's). [*p0, *p1) is the range it ran.
template <class Run>
static inline void run_pair_share(PanelPair& pair, int t, Run&& run, int* p0, int* p1) {
  const int panels = pair.panels, fixed = pair.fixed;
  if (t == 0) {
    int p = 0;
    for (; p < fixed; ++p) run(p, p + 1);
    for (; pair.taken.fetch_add(1, std::memory_order_relaxed) < panels; ++p) run(p, p + 1);
    *p0 = 0;
    *p1 = p;
  } else {
    for (int p = panels - fixed; p < panels; ++p) run(p, p + 1 < panels ? p + 1 : panels - fixed - 1);
    int p = panels - fixed - 1;
    for (; pair.taken.fetch_add(1, std::memory_order_relaxed) < panels; --p) run(p, p - 1);
    *p0 = p + 1;
    *p1 = panels;
  }
}

/// How the GEMM drivers split `panels` over the pool: one contiguous run per thread, so each thread streams
/// one stretch of weights and finds most of it in its own cache next time where a layer fits (measured
/// 1.1 → 1.35 TOPS at M = 17, K = N = 1536 on 2 threads against dynamic per-panel tasks). The runs are the
/// same on every call, except that on two threads the middle quarter goes to whichever thread gets there
/// first (PanelPair).
static inline int panel_chunks(const ThreadPool* pool, int panels) {
  const int threads = pool != nullptr ? pool->size() : 1;
  return panels < threads ? panels : threads;
}

/// Runs fn over `chunks` chunks: pinned one per thread when there is one for each, else as tasks.
static inline void run_chunks(ThreadPool* pool, int chunks, TaskFn fn, void* ctx) {
  if (chunks == (pool != nullptr ? pool->size() : 1)) {
    parallel_run_on_each(pool, fn, ctx);
  } else {
    parallel_run(pool, chunks, fn, ctx);
  }
}

/// Items [*begin, *end) of chunk `chunk` when `count` items (a GEMM's panels or rows, attention tasks) are
/// split into `chunks` contiguous runs, as even as possible.
static inline void chunk_range(int count, int chunk, int chunks, int* begin, int* end) {
  *begin = static_cast<int>(static_cast<long>(count) * chunk / chunks);
  *end = static_cast<int>(static_cast<long>(count) * (chunk + 1) / chunks);
}

/// acc[m][nr] = Σ a[r][k] · w[c][k] over k in [k_lo, k_hi) (multiples of kr, or k_hi = k_padded) of one packed
/// panel, in kQKBlock blocks, each prefetching the next; after the range's last block it prefetches from
/// `next` (the weights the thread reads next), clamped to next_end. No prefetch for one row (m = 1: see
/// qgemm.cpp). The qgemm drivers' inner loop.
void q_panel_accumulate(const QKernel& kern, const QActivations& a, const PackedQWeights& w, int panel, int k_lo,
                        int k_hi, const std::int8_t* next, const std::int8_t* next_end, std::int32_t* acc);

/// One panel's accumulators (acc[m][nr]) through the ISA's float epilogue into y's columns of that panel, the
/// rows scaled by row_scale (the activations' own scales, or a copy of them).
void q_panel_out(QEpilogueFn epilogue, const PackedQWeights& w, const QActivations& a, const float* row_scale,
                 int panel, const std::int32_t* acc, Activation act, float* y, int ldy);

/// One thread's share of qgemm's scratch (its accumulator tile), as laid out on a pool of `threads`.
std::size_t q_thread_scratch_bytes(int m, int threads);

/// The quantiser's inverse scale of a row whose max |x| is amax (every path uses this one).
static inline float quant_inverse(float amax) { return amax > 0 ? 127.0f / amax : 0.0f; }

/// Shared scalar quantiser (the reference semantics every ISA reproduces exactly), and its two steps.
void quantize_rows_portable(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale,
                            bool offset_u8);
void row_abs_max_portable(const float* x, int m, int k, int ldx, float* amax);
void quantize_slice_portable(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq,
                             bool offset_u8);
/// The signed (no +128) slice quantiser of the kernels without VNNI's u8 operand.
void quantize_slice_portable_s8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq);

}  // namespace pointact::kernels::internal
