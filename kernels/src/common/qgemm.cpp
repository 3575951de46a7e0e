#include "pointact/kernels/qgemm.h"

#include <atomic>
#include <cmath>
#include <cstring>

#include "pointact/kernels/ops.h"
#include "ukernels.h"

namespace pointact::kernels {
namespace {

using internal::align_up;
using internal::round_up;

struct QLayoutSizes {
  int n_padded, k_padded;
  std::size_t data, col_sum, scale, bias;
};

QLayoutSizes q_sizes(Isa isa, int n, int k) {
  const PackLayout l = qgemm_layout(isa);
  QLayoutSizes s{};
  s.n_padded = round_up(n, l.nr);
  s.k_padded = qgemm_k_padded(k);
  s.data = align_up(static_cast<std::size_t>(s.n_padded) * s.k_padded);
  s.col_sum = align_up(sizeof(std::int32_t) * s.n_padded);
  s.scale = align_up(sizeof(float) * s.n_padded);
  s.bias = align_up(sizeof(float) * s.n_padded);
  return s;
}

// Splits m rows into the fewest tiles of at most mr rows, as even as possible.
struct RowTiles {
  int count, base, rem;
  int start(int t) const { return t * base + (t < rem ? t : rem); }
  int rows(int t) const { return base + (t < rem ? 1 : 0); }
};
RowTiles row_tiles(int m, int mr) {
  const int count = (m + mr - 1) / mr;
  return {count, m / count, m % count};
}

struct QJob {
  const QActivations* a;
  const PackedQWeights* w;
  const internal::QKernel* kern;
  float* y;
  std::int32_t* c;  // raw int32 output instead of y
  int ld_out;
  Activation act;
  internal::QEpilogueFn epilogue;  // the ISA's compilation of the float epilogue
  std::int32_t* scratch;
  std::size_t scratch_stride;  // int32 per thread
  int chunks;
  // qlinear on a pool: each thread quantises its share of x's rows into *a, then waits for the others
  // (x == nullptr: *a is ready).
  const float* x = nullptr;
  int ldx = 0;
  std::atomic<int>* quantised = nullptr;  // threads done quantising
  internal::PanelPair* pair = nullptr;    // two threads: their shares (q_pair_task)
};

// One panel; `next` is the panel this thread reads after it (its weights are prefetched), or -1.
void q_panel(const QJob& j, int panel, int next, int thread);

void quantise_share(const QJob& j, int chunk) {
  const QActivations& a = *j.a;
  int r0 = 0, r1 = 0;
  internal::chunk_range(a.m, chunk, j.chunks, &r0, &r1);
  if (r1 > r0) {
    j.kern->quantize(j.x + static_cast<std::size_t>(r0) * j.ldx, r1 - r0, a.k, j.ldx,
                     a.data + static_cast<std::size_t>(r0) * a.k_padded, a.k_padded, a.scale + r0);
  }
  // Every thread's panels read every row: wait until all shares are written. Only on the one-chunk-per-
  // thread path (run_on_each), where all chunks run at once on distinct threads.
  j.quantised->fetch_add(1, std::memory_order_acq_rel);
  while (j.quantised->load(std::memory_order_acquire) < j.chunks) internal::cpu_relax();
}

// A task is a run of consecutive panels, so each thread streams one contiguous stretch of weights (two
// or four runs side by side, as separate streams, measured no faster).
void q_chunk_task(void* ctx, int chunk, int thread) {
  const QJob& j = *static_cast<const QJob*>(ctx);
  if (j.x != nullptr) quantise_share(j, chunk);
  int begin = 0, end = 0;
  internal::chunk_range(j.w->n_padded / j.w->layout.nr, chunk, j.chunks, &begin, &end);
  const int panels = j.w->n_padded / j.w->layout.nr;
  for (int p = begin; p < end; ++p) q_panel(j, p, p + 1 < panels ? p + 1 : -1, thread);
}

// Two threads meet in the middle (PanelPair). A panel's result does not depend on which thread computes
// it. On the shared host of bench/README, per-thread rdtsc in an M = 17 GEMM gave 124 against 150–470
// kcycles for the same number of panels. M = 17, 1536 × 1536 qlinear streamed from DRAM, alternating pass
// by pass with fixed halves: 1.047–1.077 faster; the head's 2-thread chunk with the feed-forward's w1
// split the same way (qffn.cpp): 1.070–1.137, in a loaded hour, and level (0.995–1.009) in a calm one.
void q_pair_task(void* ctx, int chunk, int thread) {
  const QJob& j = *static_cast<const QJob*>(ctx);
  if (j.x != nullptr) quantise_share(j, chunk);
  int p0 = 0, p1 = 0;
  internal::run_pair_share(
      *j.pair, chunk, [&](int p, int next) { q_panel(j, p, next, thread); }, &p0, &p1);
}

void q_epilogue(const QJob& j, int panel, const std::int32_t* acc);

void q_panel(const QJob& j, int panel, int next, int thread) {
  const PackedQWeights& w = *j.w;
  std::int32_t* acc = j.scratch + j.scratch_stride * thread;
  const std::size_t panel_bytes = static_cast<std::size_t>(w.k_padded) * w.layout.nr;
  const std::int8_t* next_w = next >= 0 ? w.data + static_cast<std::size_t>(next) * panel_bytes : nullptr;
  internal::q_panel_accumulate(*j.kern, *j.a, w, panel, 0, w.k_padded, next_w,
                               next_w != nullptr ? next_w + panel_bytes : nullptr, acc);
  q_epilogue(j, panel, acc);
}

void q_epilogue(const QJob& j, int panel, const std::int32_t* acc) {
  const PackedQWeights& w = *j.w;
  const QActivations& a = *j.a;
  const int nr = w.layout.nr;
  // The same operations in the same order on every ISA, so results are bit-identical.
  const int n0 = panel * nr;
  const int ncols = (w.n - n0 < nr) ? w.n - n0 : nr;
  const std::int32_t* col_sum = w.col_sum + n0;
  if (j.c != nullptr) {
    for (int r = 0; r < a.m; ++r) {
      const std::int32_t* ar = acc + static_cast<std::size_t>(r) * nr;
      std::int32_t* cr = j.c + static_cast<std::size_t>(r) * j.ld_out + n0;
      for (int c = 0; c < ncols; ++c) cr[c] = ar[c] - (a.offset_u8 ? 128 * col_sum[c] : 0);
    }
    return;
  }
  internal::q_panel_out(j.epilogue, w, a, a.scale, panel, acc, j.act, j.y, j.ld_out);
}

// x != nullptr: `a` is only laid out, and the rows of x are quantised into it here (on the threads when
// each has its own chunk, else first on the calling thread).
bool run_qgemm(const QActivations& a, const PackedQWeights& w, float* y, std::int32_t* c, int ld_out, Activation act,
               void* scratch, ThreadPool* pool, const float* x = nullptr, int ldx = 0) {
  const internal::QKernel* kern = internal::qkernel(w.isa);
  if (kern == nullptr || a.m <= 0 || a.k != w.k || a.offset_u8 != kern->offset_u8 || w.data == nullptr) return false;
  const int chunks = internal::panel_chunks(pool, w.n_padded / w.layout.nr);
  const bool split_quantise = x != nullptr && chunks > 1 && chunks == pool->size();
  if (x != nullptr && !split_quantise) kern->quantize(x, a.m, a.k, ldx, a.data, a.k_padded, a.scale);
  QJob job{&a,
           &w,
           kern,
           y,
           c,
           ld_out,
           act,
           internal::ekernel(w.isa)->q_epilogue,
           static_cast<std::int32_t*>(scratch),
           internal::q_thread_scratch_bytes(a.m, pool != nullptr ? pool->size() : 1) / sizeof(std::int32_t),
           chunks};
  std::atomic<int> quantised{0};
  if (split_quantise) {
    job.x = x;
    job.ldx = ldx;
    job.quantised = &quantised;
  }
  if (chunks == 2 && pool->size() == 2) {
    internal::PanelPair pair(w.n_padded / w.layout.nr);
    job.pair = &pair;
    parallel_run_on_each(pool, q_pair_task, &job);
    return true;
  }
  internal::run_chunks(pool, chunks, q_chunk_task, &job);
  return true;
}

}  // namespace

int qgemm_k_padded(int k) { return round_up(k < 1 ? 1 : k, 8); }

PackLayout qgemm_layout(Isa isa) {
  const internal::QKernel* kern = internal::qkernel(isa);
  return kern != nullptr ? kern->layout : PackLayout{};
}

std::size_t packed_qweights_bytes(Isa isa, int n, int k) {
  const QLayoutSizes s = q_sizes(isa, n, k);
  return s.data + s.col_sum + s.scale + s.bias;
}

PackedQWeights pack_qweights(Isa isa, const std::int8_t* w, const float* scale, const float* bias, int n, int k,
                             void* buffer) {
  const QLayoutSizes s = q_sizes(isa, n, k);
  PackedQWeights p;
  p.isa = isa;
  p.n = n;
  p.k = k;
  p.n_padded = s.n_padded;
  p.k_padded = s.k_padded;
  p.layout = qgemm_layout(isa);
  auto* bytes = static_cast<unsigned char*>(buffer);
  auto* data = reinterpret_cast<std::int8_t*>(bytes);
  auto* col_sum = reinterpret_cast<std::int32_t*>(bytes + s.data);
  auto* sc = reinterpret_cast<float*>(bytes + s.data + s.col_sum);
  auto* bi = reinterpret_cast<float*>(bytes + s.data + s.col_sum + s.scale);
  std::memset(buffer, 0, packed_qweights_bytes(isa, n, k));
  const int nr = p.layout.nr, kr = p.layout.kr, ksteps = s.k_padded / kr;
  for (int c = 0; c < n; ++c) {
    const int panel = c / nr, j = c % nr;
    std::int32_t sum = 0;
    for (int kk = 0; kk < k; ++kk) {
      // −128 is outside symmetric quantisation's range (and breaks the AVX2 sign trick): stored as −127
      // on every path so all paths still agree.
      const std::int8_t v = w[static_cast<std::size_t>(c) * k + kk] == -128 ? static_cast<std::int8_t>(-127)
                                                                            : w[static_cast<std::size_t>(c) * k + kk];
      const std::size_t off = ((static_cast<std::size_t>(panel) * ksteps + kk / kr) * nr + j) * kr + kk % kr;
      data[off] = v;
      sum += v;
    }
    col_sum[c] = sum;
    sc[c] = scale[c];
    if (bias != nullptr) bi[c] = bias[c];
  }
  p.data = data;
  p.col_sum = col_sum;
  p.scale = sc;
  p.bias = bias != nullptr ? bi : nullptr;
  return p;
}

std::size_t qactivations_bytes(int m, int k) {
  return align_up(static_cast<std::size_t>(m) * qgemm_k_padded(k)) + align_up(sizeof(float) * m);
}

std::size_t qgemm_scratch_bytes(int m, int num_threads) {
  const int threads = num_threads < 1 ? 1 : num_threads;
  return internal::q_thread_scratch_bytes(m, threads) * threads;
}

namespace internal {

void q_panel_out(QEpilogueFn epilogue, const PackedQWeights& w, const QActivations& a, const float* row_scale,
                 int panel, const std::int32_t* acc, Activation act, float* y, int ldy) {
  const int nr = w.layout.nr, n0 = panel * nr;
  const int cols = (w.n - n0 < nr) ? w.n - n0 : nr;
  epilogue({acc, nr, a.m, cols, a.offset_u8 ? w.col_sum + n0 : nullptr, row_scale, w.scale + n0,
            w.bias != nullptr ? w.bias + n0 : nullptr, act, y + n0, ldy});
}

std::size_t q_thread_scratch_bytes(int m, int threads) {
  const std::size_t tile = align_up(sizeof(std::int32_t) * static_cast<std::size_t>(m) * kMaxNr);
  return threads > 1 ? thread_stride_bytes(tile) : tile;
}

void q_panel_accumulate(const QKernel& kern, const QActivations& a, const PackedQWeights& w, int panel, int k_lo,
                        int k_hi, const std::int8_t* next, const std::int8_t* next_end, std::int32_t* acc) {
  const int nr = w.layout.nr, kr = w.layout.kr;
  const RowTiles tiles = row_tiles(a.m, kern.mr);
  const std::int8_t* panel_data = w.data + static_cast<std::size_t>(panel) * w.k_padded * nr;
  // One row reads its weights at one load per vpdpbusd: the tile is bound by their bandwidth, and the
  // hardware's stream prefetcher alone reads them faster than with these requests beside it. On the AMD
  // EPYC of bench/README, M = 1 with the weights in L3 (bench/kernels.sh's qgemm rows), with and without
  // them alternating pass by pass, K × N: 1536 × 6144 1.32×, 2048 × 1536 1.46×, 1536 × 1536 1.09×, 1536 ×
  // 3072 1.04× faster, 6144 × 1536 level on 1 thread; on 2, 1.02–1.18×. Streamed from DRAM 1.04–1.07× on 1
  // thread, level on 2. At M = 2 and 3 level; at M = 17 from DRAM, without them 1.5× slower. Unmeasured on
  // other machines, and for qffn's k ranges of w2 at M = 1 (the head never runs one).
  const bool prefetch_weights = a.m > 1;
  for (int k0 = k_lo; k0 < k_hi; k0 += kQKBlock) {
    const int kc = (k_hi - k0 < kQKBlock) ? k_hi - k0 : kQKBlock;
    const std::int8_t* wp = panel_data + static_cast<std::size_t>(k0) * nr;
    // The next block's weights (after the range's last block, `next`: what this thread reads next), shared
    // out over the row tiles and clamped to the end of those weights. Measured with 384 MB of weights
    // streamed from DRAM at M = 17 on the Xeon of bench/README, against every tile prefetching a fixed
    // 8 KiB ahead: 7.1 → 9.1 GB/s on one thread, 12.6 → 13.4 on two (4 KiB pages; 13.3 → 17.5 on huge pages).
    const bool last = k0 + kc >= k_hi;
    const std::int8_t* pf = last ? next : wp + static_cast<std::size_t>(kc) * nr;
    // Within the range: up to the weights' end on the whole k (the next panel follows), else the range's end.
    const std::int8_t* range_end = k_hi == w.k_padded ? w.data + static_cast<std::size_t>(w.n_padded) * w.k_padded
                                                      : panel_data + static_cast<std::size_t>(k_hi) * nr;
    const std::int8_t* pf_end = last ? next_end : range_end;
    const std::size_t next_bytes = static_cast<std::size_t>(kQKBlock) * nr;  // at most a full block
    const std::size_t left = prefetch_weights && pf < pf_end ? static_cast<std::size_t>(pf_end - pf) : 0;
    auto at = [&](std::size_t offset) { return pf + (offset < left ? offset : left); };
    for (int t = 0; t < tiles.count; ++t) {
      const int r0 = tiles.start(t);
      kern.tile(a.data + static_cast<std::size_t>(r0) * a.k_padded + k0, a.k_padded, tiles.rows(t), wp, kc / kr,
                acc + static_cast<std::size_t>(r0) * nr, nr, k0 > k_lo, at(next_bytes * t / tiles.count),
                at(next_bytes * (t + 1) / tiles.count));
    }
  }
}

}  // namespace internal

namespace {

// The activations' layout in `buffer`, not yet written.
QActivations q_activations_in(Isa isa, int m, int k, void* buffer) {
  const internal::QKernel* kern = internal::qkernel(isa);
  QActivations a;
  a.m = m;
  a.k = k;
  a.k_padded = qgemm_k_padded(k);
  a.offset_u8 = kern != nullptr && kern->offset_u8;
  auto* bytes = static_cast<unsigned char*>(buffer);
  a.data = reinterpret_cast<std::int8_t*>(bytes);
  a.scale = reinterpret_cast<float*>(bytes + align_up(static_cast<std::size_t>(m) * a.k_padded));
  return a;
}

}  // namespace

QActivations quantize_rows(Isa isa, const float* x, int m, int k, int ldx, void* buffer) {
  const internal::QKernel* kern = internal::qkernel(isa);
  const QActivations a = q_activations_in(isa, m, k, buffer);
  if (kern != nullptr) kern->quantize(x, m, k, ldx, a.data, a.k_padded, a.scale);
  return a;
}

bool qgemm(const QActivations& a, const PackedQWeights& w, float* y, int ldy, Activation act, void* scratch,
           ThreadPool* pool) {
  return run_qgemm(a, w, y, nullptr, ldy, act, scratch, pool);
}

bool qgemm_s32(const QActivations& a, const PackedQWeights& w, std::int32_t* c, int ldc, void* scratch,
               ThreadPool* pool) {
  return run_qgemm(a, w, nullptr, c, ldc, Activation::kNone, scratch, pool);
}

std::size_t qlinear_workspace_bytes(int m, int k, int num_threads) {
  return qactivations_bytes(m, k) + qgemm_scratch_bytes(m, num_threads);
}

QActivations qlinear_input(Isa isa, int m, int k, void* workspace) { return q_activations_in(isa, m, k, workspace); }

bool qlinear(const float* x, int m, int ldx, const PackedQWeights& w, float* y, int ldy, Activation act,
             void* workspace, ThreadPool* pool) {
  if (internal::qkernel(w.isa) == nullptr) return false;
  // Quantised inside the GEMM's job, each thread its share of the rows: on a pool the quantiser no longer
  // runs on one thread while the others wait (the same bytes: rows are quantised independently).
  const QActivations a = q_activations_in(w.isa, m, w.k, workspace);
  return run_qgemm(a, w, y, nullptr, ldy, act, static_cast<unsigned char*>(workspace) + qactivations_bytes(m, w.k),
                   pool, x, ldx);
}

namespace internal {

namespace {

float row_abs_max_one(const float* xr, int k) {
  float amax = 0;
  for (int c = 0; c < k; ++c) amax = std::fabs(xr[c]) > amax ? std::fabs(xr[c]) : amax;
  return amax;
}

void quantize_row_portable(const float* xr, int k, float inv, std::int8_t* qr, bool offset_u8) {
  for (int c = 0; c < k; ++c) {
    float q = std::nearbyint(xr[c] * inv);
    q = q > 127.0f ? 127.0f : (q < -127.0f ? -127.0f : q);
    if (q != q) q = 0.0f;  // NaN: callers validate inputs; this only avoids undefined conversion
    const int qi = static_cast<int>(q);
    qr[c] = offset_u8 ? static_cast<std::int8_t>(static_cast<std::uint8_t>(qi + 128)) : static_cast<std::int8_t>(qi);
  }
}

}  // namespace

void quantize_rows_portable(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale,
                            bool offset_u8) {
  for (int r = 0; r < m; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    std::int8_t* qr = data + static_cast<std::size_t>(r) * k_padded;
    const float amax = row_abs_max_one(xr, k);
    scale[r] = amax / 127.0f;
    quantize_row_portable(xr, k, quant_inverse(amax), qr, offset_u8);
    for (int c = k; c < k_padded; ++c) qr[c] = offset_u8 ? static_cast<std::int8_t>(0x80) : 0;
  }
}

void row_abs_max_portable(const float* x, int m, int k, int ldx, float* amax) {
  for (int r = 0; r < m; ++r) amax[r] = row_abs_max_one(x + static_cast<std::size_t>(r) * ldx, k);
}

void quantize_slice_portable(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq,
                             bool offset_u8) {
  for (int r = 0; r < m; ++r) {
    quantize_row_portable(x + static_cast<std::size_t>(r) * ldx, k, quant_inverse(amax[r]),
                          data + static_cast<std::size_t>(r) * ldq, offset_u8);
  }
}

void quantize_slice_portable_s8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq) {
  quantize_slice_portable(x, m, k, ldx, amax, data, ldq, false);
}

}  // namespace internal
}  // namespace pointact::kernels
