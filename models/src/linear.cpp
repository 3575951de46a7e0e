#include "linear.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pointact::models {

AlignedBytes aligned_bytes(std::size_t n) {
  auto* p = static_cast<unsigned char*>(std::aligned_alloc(64, (n + 63) / 64 * 64 + 64));
  if (p != nullptr) std::memset(p, 0, (n + 63) / 64 * 64 + 64);
  return AlignedBytes(p);
}

unsigned char* store_bytes(WeightStore* store, std::size_t n) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20, kSlab = std::size_t{64} << 20;
  const std::size_t bytes = (n + 63) / 64 * 64 + 64;
  if (bytes > store->left) {
    const std::size_t slab = bytes > kSlab ? (bytes + kHugePage - 1) / kHugePage * kHugePage : kSlab;
    auto* p = static_cast<unsigned char*>(std::aligned_alloc(kHugePage, slab));
    if (p == nullptr) return nullptr;
    // A hint: refused (THP set to never, an old kernel) the slab stays on 4 KiB pages. Untouched, the
    // slab's unused tail never becomes resident, so nothing is zeroed here but what is handed out.
    (void)::madvise(p, slab, MADV_HUGEPAGE);
    store->slabs.emplace_back(p);
    store->next = p;
    store->left = slab;
  }
  unsigned char* out = store->next;
  std::memset(out, 0, bytes);
  store->next += bytes;
  store->left -= bytes;
  return out;
}

void quantize_per_channel(const std::vector<float>& w, int out, int in, std::vector<std::int8_t>* q,
                          std::vector<float>* scale) {
  q->resize(static_cast<std::size_t>(out) * in);
  scale->resize(out);
  for (int o = 0; o < out; ++o) {
    float amax = 0;
    for (int i = 0; i < in; ++i) amax = std::max(amax, std::fabs(w[static_cast<std::size_t>(o) * in + i]));
    (*scale)[o] = amax / 127.0f;
    const float inv = amax > 0 ? 127.0f / amax : 0.0f;
    for (int i = 0; i < in; ++i) {
      const float v = std::nearbyint(w[static_cast<std::size_t>(o) * in + i] * inv);
      (*q)[static_cast<std::size_t>(o) * in + i] = static_cast<std::int8_t>(std::clamp(v, -127.0f, 127.0f));
    }
  }
}

bool apply(const Linear& l, const float* x, int m, int ldx, float* y, int ldy, kernels::Activation act, void* qws,
           kernels::ThreadPool* pool) {
  switch (l.kind) {
    case Kind::kF32:
      return kernels::sgemm(x, m, ldx, l.w, y, ldy, act, pool);
    case Kind::kW8A8:
      return kernels::qlinear(x, m, ldx, l.qw, y, ldy, act, qws, pool);
    case Kind::kInt8WeightOnly:
      return kernels::wgemm(x, m, ldx, l.ww, y, ldy, act, pool);
  }
  return false;
}

std::size_t packed_bytes(kernels::Isa isa, const Linear& l) {
  switch (l.kind) {
    case Kind::kF32:
      return kernels::packed_sweights_bytes(isa, l.out, l.in);
    case Kind::kW8A8:
      return kernels::packed_qweights_bytes(isa, l.out, l.in);
    case Kind::kInt8WeightOnly:
      return kernels::packed_wweights_bytes(isa, l.out, l.in);
  }
  return 0;
}

}  // namespace pointact::models
