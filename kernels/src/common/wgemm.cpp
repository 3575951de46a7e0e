#include "pointact/kernels/wgemm.h"

#include <cstring>

#include "pointact/kernels/ops.h"
#include "ukernels.h"

namespace pointact::kernels {
namespace {

using internal::align_up;
using internal::round_up;

struct WJob {
  const float* x;
  int m, ldx;
  const PackedWWeights* w;
  const internal::WKernel* kern;
  float* y;
  int ldy;
  Activation act;
  internal::ActivateFn activate;  // the ISA's compilation of the activation loops
  int chunks;                     // contiguous runs of panels, one per thread
};

void panel_work(const WJob& j, int panel) {
  const PackedWWeights& w = *j.w;
  const int nr = w.layout.nr;
  alignas(64) float acc[internal::kMaxMr * internal::kMaxNr];
  const std::int8_t* wp = w.data + static_cast<std::size_t>(panel) * w.k * nr;
  const int n0 = panel * nr;
  const int ncols = (w.n - n0 < nr) ? w.n - n0 : nr;
  for (int r0 = 0; r0 < j.m; r0 += j.kern->mr) {
    const int rows = (j.m - r0 < j.kern->mr) ? j.m - r0 : j.kern->mr;
    j.kern->tile(j.x + static_cast<std::size_t>(r0) * j.ldx, j.ldx, rows, wp, w.k, acc, nr, false);
    for (int r = 0; r < rows; ++r) {
      float* yr = j.y + static_cast<std::size_t>(r0 + r) * j.ldy + n0;
      const float* ar = acc + static_cast<std::size_t>(r) * nr;
      for (int c = 0; c < ncols; ++c) yr[c] = ar[c] * w.scale[n0 + c];
      if (w.bias != nullptr) {
        for (int c = 0; c < ncols; ++c) yr[c] = yr[c] + w.bias[n0 + c];
      }
      j.activate(j.act, yr, static_cast<std::size_t>(ncols));
    }
  }
}

// Each thread streams one contiguous stretch of weights, the same on every call.
void w_panel_task(void* ctx, int chunk, int /*thread*/) {
  const WJob& j = *static_cast<const WJob*>(ctx);
  int begin = 0, end = 0;
  internal::chunk_range(j.w->n_padded / j.w->layout.nr, chunk, j.chunks, &begin, &end);
  for (int p = begin; p < end; ++p) panel_work(j, p);
}

}  // namespace

PackLayout wgemm_layout(Isa isa) {
  const internal::WKernel* kern = internal::wkernel(isa);
  return kern != nullptr ? kern->layout : PackLayout{};
}

std::size_t packed_wweights_bytes(Isa isa, int n, int k) {
  const int np = round_up(n, wgemm_layout(isa).nr);
  return align_up(static_cast<std::size_t>(np) * k) + 2 * align_up(sizeof(float) * np);
}

PackedWWeights pack_wweights(Isa isa, const std::int8_t* w, const float* scale, const float* bias, int n, int k,
                             void* buffer) {
  PackedWWeights p;
  p.isa = isa;
  p.n = n;
  p.k = k;
  p.layout = wgemm_layout(isa);
  const int nr = p.layout.nr;
  p.n_padded = round_up(n, nr);
  std::memset(buffer, 0, packed_wweights_bytes(isa, n, k));
  auto* bytes = static_cast<unsigned char*>(buffer);
  auto* data = reinterpret_cast<std::int8_t*>(bytes);
  const std::size_t data_bytes = align_up(static_cast<std::size_t>(p.n_padded) * k);
  auto* sc = reinterpret_cast<float*>(bytes + data_bytes);
  auto* bi = reinterpret_cast<float*>(bytes + data_bytes + align_up(sizeof(float) * p.n_padded));
  for (int c = 0; c < n; ++c) {
    const int panel = c / nr, j = c % nr;
    for (int kk = 0; kk < k; ++kk) {
      data[(static_cast<std::size_t>(panel) * k + kk) * nr + j] = w[static_cast<std::size_t>(c) * k + kk];
    }
    sc[c] = scale[c];
    if (bias != nullptr) bi[c] = bias[c];
  }
  p.data = data;
  p.scale = sc;
  p.bias = bias != nullptr ? bi : nullptr;
  return p;
}

bool wgemm(const float* x, int m, int ldx, const PackedWWeights& w, float* y, int ldy, Activation act,
           ThreadPool* pool) {
  const internal::WKernel* kern = internal::wkernel(w.isa);
  if (kern == nullptr || m <= 0) return false;
  const int chunks = internal::panel_chunks(pool, w.n_padded / w.layout.nr);
  WJob job{x, m, ldx, &w, kern, y, ldy, act, internal::ekernel(w.isa)->activate, chunks};
  internal::run_chunks(pool, chunks, w_panel_task, &job);
  return true;
}

}  // namespace pointact::kernels
