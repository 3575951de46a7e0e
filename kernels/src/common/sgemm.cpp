#include "pointact/kernels/sgemm.h"

#include <cstring>

#include "pointact/kernels/ops.h"
#include "ukernels.h"

namespace pointact::kernels {
namespace {

using internal::align_up;
using internal::round_up;

struct SJob {
  const float* x;
  int m, ldx;
  const PackedSWeights* w;
  const internal::SKernel* kern;
  float* y;
  int ldy;
  Activation act;
  internal::ActivateFn activate;  // the ISA's compilation of the activation loops
  int chunks;                     // contiguous runs of panels, one per thread
};

void panel_work(const SJob& j, int panel) {
  const PackedSWeights& w = *j.w;
  const int nr = w.layout.nr, mr = j.kern->mr;
  // Accumulators for every row of this panel: 64 rows × 64 columns at most per pass.
  alignas(64) float acc[64 * internal::kMaxNr];
  const float* panel_data = w.data + static_cast<std::size_t>(panel) * w.k * nr;
  const int n0 = panel * nr;
  const int ncols = (w.n - n0 < nr) ? w.n - n0 : nr;
  for (int m0 = 0; m0 < j.m; m0 += 64) {
    const int mrows = (j.m - m0 < 64) ? j.m - m0 : 64;
    if (w.k == 0) std::memset(acc, 0, sizeof acc);  // no k: the output is the bias alone
    for (int k0 = 0; k0 < w.k; k0 += internal::kSKBlock) {
      const int kc = (w.k - k0 < internal::kSKBlock) ? w.k - k0 : internal::kSKBlock;
      for (int r0 = 0; r0 < mrows; r0 += mr) {
        const int rows = (mrows - r0 < mr) ? mrows - r0 : mr;
        j.kern->tile(j.x + static_cast<std::size_t>(m0 + r0) * j.ldx + k0, j.ldx, rows,
                     panel_data + static_cast<std::size_t>(k0) * nr, kc, acc + static_cast<std::size_t>(r0) * nr, nr,
                     k0 > 0);
      }
    }
    for (int r = 0; r < mrows; ++r) {
      float* yr = j.y + static_cast<std::size_t>(m0 + r) * j.ldy + n0;
      const float* ar = acc + static_cast<std::size_t>(r) * nr;
      if (w.bias != nullptr) {
        for (int c = 0; c < ncols; ++c) yr[c] = ar[c] + w.bias[n0 + c];
      } else {
        for (int c = 0; c < ncols; ++c) yr[c] = ar[c];
      }
      j.activate(j.act, yr, static_cast<std::size_t>(ncols));
    }
  }
}

// Each thread streams one contiguous stretch of weights, the same on every call.
void s_panel_task(void* ctx, int chunk, int /*thread*/) {
  const SJob& j = *static_cast<const SJob*>(ctx);
  int begin = 0, end = 0;
  internal::chunk_range(j.w->n_padded / j.w->layout.nr, chunk, j.chunks, &begin, &end);
  for (int p = begin; p < end; ++p) panel_work(j, p);
}

}  // namespace

PackLayout sgemm_layout(Isa isa) {
  const internal::SKernel* kern = internal::skernel(isa);
  return kern != nullptr ? kern->layout : PackLayout{};
}

std::size_t packed_sweights_bytes(Isa isa, int n, int k) {
  const int np = round_up(n, sgemm_layout(isa).nr);
  return align_up(sizeof(float) * static_cast<std::size_t>(np) * k) + align_up(sizeof(float) * np);
}

PackedSWeights pack_sweights(Isa isa, const float* w, const float* bias, int n, int k, void* buffer) {
  PackedSWeights p;
  p.isa = isa;
  p.n = n;
  p.k = k;
  p.layout = sgemm_layout(isa);
  const int nr = p.layout.nr;
  p.n_padded = round_up(n, nr);
  std::memset(buffer, 0, packed_sweights_bytes(isa, n, k));
  auto* data = static_cast<float*>(buffer);
  auto* bi = reinterpret_cast<float*>(static_cast<unsigned char*>(buffer) +
                                      align_up(sizeof(float) * static_cast<std::size_t>(p.n_padded) * k));
  for (int c = 0; c < n; ++c) {
    const int panel = c / nr, j = c % nr;
    for (int kk = 0; kk < k; ++kk) {
      data[(static_cast<std::size_t>(panel) * k + kk) * nr + j] = w[static_cast<std::size_t>(c) * k + kk];
    }
    if (bias != nullptr) bi[c] = bias[c];
  }
  p.data = data;
  p.bias = bias != nullptr ? bi : nullptr;
  return p;
}

bool sgemm(const float* x, int m, int ldx, const PackedSWeights& w, float* y, int ldy, Activation act,
           ThreadPool* pool) {
  const internal::SKernel* kern = internal::skernel(w.isa);
  if (kern == nullptr || m <= 0) return false;
  const int chunks = internal::panel_chunks(pool, w.n_padded / w.layout.nr);
  SJob job{x, m, ldx, &w, kern, y, ldy, act, internal::ekernel(w.isa)->activate, chunks};
  internal::run_chunks(pool, chunks, s_panel_task, &job);
  return true;
}

}  // namespace pointact::kernels
