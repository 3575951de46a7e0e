// The W8A8 feed-forward pair in one job: y = w2 · act(w1 · x), the bytes of qlinear(w1) then qlinear(w2).
// qlinear splits each GEMM by output panels, so the second one's input rows (every hidden unit of every
// row) cross between the cores twice per pair: read as floats to quantise a thread's rows, then as int8 by
// every thread. Here each thread quantises and multiplies only the hidden units its own w1 panels wrote
// (w2 split along k, exact int32 partial sums): of h only the rows' max |h| crosses, and w2's partial sums
// instead of its input (x's quantised rows cross as in qlinear).
#include <atomic>

#include "pointact/kernels/qgemm.h"
#include "ukernels.h"

namespace pointact::kernels {
namespace {

using internal::align_up;

struct FfnJob {
  const internal::QKernel* kern;
  internal::QEpilogueFn epilogue;
  const float* x;
  int ldx;
  const PackedQWeights *w1, *w2;
  Activation act;
  float* h;
  int ldh;
  float* y;
  int ldy;
  QActivations a1, a2;    // a2.scale unused: each thread keeps its own copy of the rows' scales
  std::int32_t* partial;  // [threads][partial_stride]: each thread's [w2 panels][m][nr2]
  std::size_t partial_stride;
  float* rows;  // [threads][rows_stride] per thread: its max |h| per row, the whole rows' max, their scales
  std::size_t rows_stride;
  std::int32_t* scratch;  // [threads][scratch_stride]
  std::size_t scratch_stride;
  int threads;
  std::atomic<int>* arrived;
  internal::PanelPair* pair;  // two threads: their shares of w1's panels (step 2), else nullptr
};

// Every thread's step `step` is done (steps count from 1; only with one chunk per distinct thread at once).
void barrier(const FfnJob& j, int step) {
  j.arrived->fetch_add(1, std::memory_order_acq_rel);
  while (j.arrived->load(std::memory_order_acquire) < step * j.threads) internal::cpu_relax();
}

// w1 · x into h for one panel; `next` is the panel of w1 this thread reads after it (prefetched), or -1.
void w1_panel(const FfnJob& j, int p, int next, std::int32_t* acc) {
  const PackedQWeights& w1 = *j.w1;
  const std::size_t panel_bytes = static_cast<std::size_t>(w1.k_padded) * w1.layout.nr;
  const std::int8_t* next_w = next >= 0 ? w1.data + static_cast<std::size_t>(next) * panel_bytes : nullptr;
  internal::q_panel_accumulate(*j.kern, j.a1, w1, p, 0, w1.k_padded, next_w,
                               next_w != nullptr ? next_w + panel_bytes : nullptr, acc);
  internal::q_panel_out(j.epilogue, w1, j.a1, j.a1.scale, p, acc, j.act, j.h, j.ldh);
}

void ffn_task(void* ctx, int t, int /*thread*/) {
  const FfnJob& j = *static_cast<const FfnJob*>(ctx);
  const PackedQWeights &w1 = *j.w1, &w2 = *j.w2;
  const int m = j.a1.m, nr1 = w1.layout.nr, nr2 = w2.layout.nr;
  std::int32_t* acc = j.scratch + j.scratch_stride * t;

  // 1. This thread's rows of x, then every thread reads all of them.
  int r0 = 0, r1 = 0;
  internal::chunk_range(m, t, j.threads, &r0, &r1);
  if (r1 > r0) {
    j.kern->quantize(j.x + static_cast<std::size_t>(r0) * j.ldx, r1 - r0, j.a1.k, j.ldx,
                     j.a1.data + static_cast<std::size_t>(r0) * j.a1.k_padded, j.a1.k_padded, j.a1.scale + r0);
  }
  barrier(j, 1);
  // The other threads' rows, requested all at once: the first panel's tiles would pull them in one line at
  // a time from the other core's cache. On the AMD EPYC of bench/README, its two vCPUs on two chiplets, the
  // head's 2-thread warm chunk was 1.9–4.6 % faster with this prefetch and one of the partial sums before
  // step 5 than without either (three runs of 40 chunks alternating between the two); the second, measured
  // alone, was 1 % slower and was dropped.
  internal::prefetch_l2(j.a1.data, j.a1.data + static_cast<std::size_t>(r0) * j.a1.k_padded);
  internal::prefetch_l2(j.a1.data + static_cast<std::size_t>(r1) * j.a1.k_padded,
                        j.a1.data + static_cast<std::size_t>(m) * j.a1.k_padded);

  // 2. w1's panels of this thread → its hidden units h[:, c0..c1). On two threads the threads meet in the
  // middle (PanelPair): each one's panels stay contiguous, so its hidden units and k range of w2 are one
  // range, known once its share is done (the sums are exact, so the bytes do not depend on the split).
  // With fixed ranges, after its last panel it prefetches the start of its k range of w2, read next.
  int p0 = 0, p1 = 0, c0 = 0, c1 = 0, k_hi = 0;
  std::size_t k_bytes = 0;  // of that k range, per w2 panel
  auto set_k_range = [&] {
    c0 = p0 * nr1 < w1.n ? p0 * nr1 : w1.n;
    c1 = p1 * nr1 < w1.n ? p1 * nr1 : w1.n;
    k_hi = t == j.threads - 1 ? j.a2.k_padded : c1;  // the last range also takes the zero padding
    k_bytes = static_cast<std::size_t>(k_hi - c0) * nr2;
  };
  const std::int8_t* w2_end = w2.data + static_cast<std::size_t>(w2.n_padded) * w2.k_padded;
  const std::int8_t* w1_end = w1.data + static_cast<std::size_t>(w1.n_padded) * w1.k_padded;
  // This thread's k range of w2 panel q.
  auto w2_range = [&](int q) { return w2.data + (static_cast<std::size_t>(q) * w2.k_padded + c0) * nr2; };
  if (j.pair != nullptr) {
    internal::run_pair_share(
        *j.pair, t, [&](int p, int next) { w1_panel(j, p, next, acc); }, &p0, &p1);
    set_k_range();
  } else {
    internal::chunk_range(w1.n_padded / nr1, t, j.threads, &p0, &p1);
    set_k_range();
    for (int p = p0; p < p1; ++p) {
      const bool last = p + 1 == p1;
      const std::int8_t* next = last ? w2_range(0) : w1.data + static_cast<std::size_t>(p + 1) * w1.k_padded * nr1;
      internal::q_panel_accumulate(*j.kern, j.a1, w1, p, 0, w1.k_padded, next, last ? next + k_bytes : w1_end, acc);
      internal::q_panel_out(j.epilogue, w1, j.a1, j.a1.scale, p, acc, j.act, j.h, j.ldh);
    }
  }

  // 3. The rows' max |h| over all threads (a max is exact in any order: the bytes of one quantiser pass),
  // then this thread's columns of h quantised with it.
  // Every thread has at least one w1 panel (qffn fuses only then), so c0 < c1 ≤ w1.n: p0 < the panel count.
  float* own = j.rows + j.rows_stride * t;
  float* whole = own + m;
  j.kern->row_abs_max(j.h + c0, m, c1 - c0, j.ldh, own);
  barrier(j, 2);
  float* row_scale = whole + m;
  for (int r = 0; r < m; ++r) {
    float v = 0.0f;
    for (int u = 0; u < j.threads; ++u) {
      const float p = j.rows[j.rows_stride * u + r];
      v = p > v ? p : v;
    }
    whole[r] = v;
    row_scale[r] = v / 127.0f;
  }
  j.kern->quantize_slice(j.h + c0, m, c1 - c0, j.ldh, whole, j.a2.data + c0, j.a2.k_padded);
  if (t == j.threads - 1) {
    for (int r = 0; r < m; ++r) {
      std::int8_t* qr = j.a2.data + static_cast<std::size_t>(r) * j.a2.k_padded;
      for (int c = j.a2.k; c < j.a2.k_padded; ++c) qr[c] = j.a2.offset_u8 ? static_cast<std::int8_t>(0x80) : 0;
    }
  }

  // 4. Every w2 panel over this thread's k range: int32 partial sums.
  const int panels2 = w2.n_padded / nr2;
  const std::size_t panel_acc = static_cast<std::size_t>(m) * nr2;
  std::int32_t* mine = j.partial + j.partial_stride * t;
  for (int q = 0; q < panels2; ++q) {
    std::int32_t* out = mine + static_cast<std::size_t>(q) * panel_acc;
    // After the range: the same range of the next panel (no further: the rest is another thread's).
    const bool last = q + 1 == panels2;
    const std::int8_t* next = last ? w2_end : w2_range(q + 1);
    internal::q_panel_accumulate(*j.kern, j.a2, w2, q, c0, k_hi, next, last ? w2_end : next + k_bytes, out);
  }
  barrier(j, 3);

  // 5. This thread's w2 panels: the partial sums added (exact), then the one epilogue.
  int q0 = 0, q1 = 0;
  internal::chunk_range(panels2, t, j.threads, &q0, &q1);
  for (int q = q0; q < q1; ++q) {
    const std::int32_t* first = j.partial + static_cast<std::size_t>(q) * panel_acc;  // thread 0's
    for (std::size_t i = 0; i < panel_acc; ++i) acc[i] = first[i];
    for (int u = 1; u < j.threads; ++u) {
      const std::int32_t* p = j.partial + j.partial_stride * u + static_cast<std::size_t>(q) * panel_acc;
      for (std::size_t i = 0; i < panel_acc; ++i) acc[i] += p[i];
    }
    internal::q_panel_out(j.epilogue, w2, j.a2, row_scale, q, acc, Activation::kNone, j.y, j.ldy);
  }
}

// Per thread, each region on its own pages (internal::thread_stride_bytes): its rows' max |h|, the whole rows'
// max and their scales; its partial sums of every w2 panel.
std::size_t rows_stride_bytes(int m) {
  return internal::thread_stride_bytes(align_up(sizeof(float) * 3 * static_cast<std::size_t>(m)));
}
std::size_t partial_stride_bytes(Isa isa, int m, int n) {
  const std::size_t n_padded = static_cast<std::size_t>(internal::round_up(n, qgemm_layout(isa).nr));
  return internal::thread_stride_bytes(sizeof(std::int32_t) * n_padded * m);
}

}  // namespace

bool qffn_fuses(const PackedQWeights& w1, const PackedQWeights& w2, int threads) {
  // Every layout's nr is a multiple of its kr, so the k ranges (w1's panel boundaries) fit w2's k steps.
  return threads > 1 && w1.n_padded / w1.layout.nr >= threads && w2.n_padded / w2.layout.nr >= threads;
}

std::size_t qffn_workspace_bytes(Isa isa, int m, int k, int hidden, int n, int num_threads) {
  const int threads = num_threads < 1 ? 1 : num_threads;
  // Covers the fallback too: qlinear's workspace for either GEMM is one activation buffer plus the scratch.
  const std::size_t fused = threads > 1 ? (partial_stride_bytes(isa, m, n) + rows_stride_bytes(m)) * threads : 0;
  return qactivations_bytes(m, k) + qactivations_bytes(m, hidden) + fused + qgemm_scratch_bytes(m, threads);
}

bool qffn(const float* x, int m, int ldx, const PackedQWeights& w1, Activation act, const PackedQWeights& w2, float* h,
          int ldh, float* y, int ldy, void* workspace, ThreadPool* pool) {
  const internal::QKernel* kern = internal::qkernel(w1.isa);
  if (kern == nullptr || w2.isa != w1.isa || w2.k != w1.n || m <= 0 || w1.data == nullptr || w2.data == nullptr) {
    return false;
  }
  const int threads = pool != nullptr ? pool->size() : 1;
  if (!qffn_fuses(w1, w2, threads)) {
    return qlinear(x, m, ldx, w1, h, ldh, act, workspace, pool) &&
           qlinear(h, m, ldh, w2, y, ldy, Activation::kNone, workspace, pool);
  }
  auto* bytes = static_cast<unsigned char*>(workspace);
  FfnJob j{};
  j.kern = kern;
  j.epilogue = internal::ekernel(w1.isa)->q_epilogue;
  j.x = x;
  j.ldx = ldx;
  j.w1 = &w1;
  j.w2 = &w2;
  j.act = act;
  j.h = h;
  j.ldh = ldh;
  j.y = y;
  j.ldy = ldy;
  j.a1 = qlinear_input(w1.isa, m, w1.k, bytes);
  bytes += qactivations_bytes(m, w1.k);
  j.a2 = qlinear_input(w2.isa, m, w2.k, bytes);
  bytes += qactivations_bytes(m, w2.k);
  j.partial = reinterpret_cast<std::int32_t*>(bytes);
  const std::size_t partial_bytes = partial_stride_bytes(w2.isa, m, w2.n);
  j.partial_stride = partial_bytes / sizeof(std::int32_t);
  bytes += partial_bytes * threads;
  j.rows = reinterpret_cast<float*>(bytes);
  j.rows_stride = rows_stride_bytes(m) / sizeof(float);
  bytes += rows_stride_bytes(m) * threads;
  j.scratch = reinterpret_cast<std::int32_t*>(bytes);
  j.scratch_stride = internal::q_thread_scratch_bytes(m, threads) / sizeof(std::int32_t);
  j.threads = threads;
  std::atomic<int> arrived{0};
  j.arrived = &arrived;
  internal::PanelPair pair(w1.n_padded / w1.layout.nr);
  j.pair = threads == 2 ? &pair : nullptr;
  parallel_run_on_each(pool, ffn_task, &j);
  return true;
}

}  // namespace pointact::kernels
