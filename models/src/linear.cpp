#include "linear.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

namespace pointact::models {

AlignedBytes aligned_bytes(std::size_t n) {
  auto* p = static_cast<unsigned char*>(std::aligned_alloc(64, (n + 63) / 64 * 64 + 64));
  if (p != nullptr) std::memset(p, 0, (n + 63) / 64 * 64 + 64);
  return AlignedBytes(p);
}

void Unmap::operator()(unsigned char* p) const {
  if (p != nullptr && bytes > 0) ::munmap(p, bytes);
}

namespace {

constexpr std::size_t kPage = 4096, kHugePage = std::size_t{2} << 20, kSlab = std::size_t{64} << 20;

// Unmaps the slab's pages past `used_end` (rounded up to a page).
void trim_slab(MappedBytes* slab, const unsigned char* used_end) {
  unsigned char* base = slab->get();
  const std::size_t keep = (static_cast<std::size_t>(used_end - base) + kPage - 1) / kPage * kPage;
  if (base == nullptr || keep >= slab->get_deleter().bytes) return;
  ::munmap(base + keep, slab->get_deleter().bytes - keep);
  slab->get_deleter().bytes = keep;
}

// `bytes` (a multiple of 2 MiB) mapped at a 2 MiB boundary: map 2 MiB more and unmap the ends.
MappedBytes map_slab(std::size_t bytes) {
  const std::size_t mapped = bytes + kHugePage;
  void* raw = ::mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return MappedBytes();
  auto* begin = static_cast<unsigned char*>(raw);
  const std::uintptr_t addr = reinterpret_cast<std::uintptr_t>(begin);
  unsigned char* aligned = begin + ((kHugePage - addr % kHugePage) % kHugePage);
  if (aligned > begin) ::munmap(begin, static_cast<std::size_t>(aligned - begin));
  unsigned char* end = aligned + bytes;
  if (end < begin + mapped) ::munmap(end, static_cast<std::size_t>(begin + mapped - end));
  // A hint: refused (THP set to never, an old kernel), the slab stays on 4 KiB pages.
  (void)::madvise(aligned, bytes, MADV_HUGEPAGE);
  return MappedBytes(aligned, Unmap{bytes});
}

}  // namespace

unsigned char* store_bytes(WeightStore* store, std::size_t n) {
  const std::size_t bytes = (n + 63) / 64 * 64 + 64;
  if (bytes > store->left) {
    if (!store->slabs.empty()) trim_slab(&store->slabs.back(), store->next);
    store->left = 0;  // the old slab's end is gone, even if no new slab can be mapped
    const std::size_t slab = bytes > kSlab ? (bytes + kHugePage - 1) / kHugePage * kHugePage : kSlab;
    MappedBytes mapped = map_slab(slab);
    if (!mapped) return nullptr;
    store->next = mapped.get();
    store->left = slab;
    store->slabs.push_back(std::move(mapped));
  }
  // Fresh anonymous pages are zero already; zeroed anyway, as aligned_bytes() promises the same.
  unsigned char* out = store->next;
  std::memset(out, 0, bytes);
  store->next += bytes;
  store->left -= bytes;
  return out;
}

void store_trim(WeightStore* store) {
  if (store->slabs.empty()) return;
  trim_slab(&store->slabs.back(), store->next);
  store->left = 0;
}

std::size_t store_mapped_bytes(const WeightStore& store) {
  std::size_t total = 0;
  for (const MappedBytes& s : store.slabs) total += s.get_deleter().bytes;
  return total;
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

kernels::QActivations quantise_input(const Linear& l, const float* x, int m, int ldx, void* buffer) {
  return kernels::quantize_rows(l.qw.isa, x, m, l.in, ldx, buffer);
}

bool apply_quantised(const Linear& l, const kernels::QActivations& xq, float* y, int ldy, kernels::Activation act,
                     void* scratch, kernels::ThreadPool* pool) {
  return l.kind == Kind::kW8A8 && kernels::qgemm(xq, l.qw, y, ldy, act, scratch, pool);
}

bool apply_same_input(const Linear& l, const Linear& previous, const float* x, int m, int ldx, float* y, int ldy,
                      kernels::Activation act, void* qws, kernels::ThreadPool* pool) {
  if (l.kind != Kind::kW8A8 || previous.kind != Kind::kW8A8 || l.qw.isa != previous.qw.isa || l.in != previous.in) {
    return apply(l, x, m, ldx, y, ldy, act, qws, pool);
  }
  const kernels::QActivations xq = kernels::qlinear_input(l.qw.isa, m, l.in, qws);
  return apply_quantised(l, xq, y, ldy, act, static_cast<unsigned char*>(qws) + kernels::qactivations_bytes(m, l.in),
                         pool);
}

namespace {
bool fusable(const Linear& l1, const Linear& l2) {
  return l1.kind == Kind::kW8A8 && l2.kind == Kind::kW8A8 && l1.qw.isa == l2.qw.isa && l2.in == l1.out;
}
}  // namespace

bool apply_ffn(const Linear& l1, const Linear& l2, const float* x, int m, int ldx, float* h, int ldh, float* y, int ldy,
               kernels::Activation act, void* qws, kernels::ThreadPool* pool) {
  if (!fusable(l1, l2)) {
    return apply(l1, x, m, ldx, h, ldh, act, qws, pool) &&
           apply(l2, h, m, ldh, y, ldy, kernels::Activation::kNone, qws, pool);
  }
  return kernels::qffn(x, m, ldx, l1.qw, act, l2.qw, h, ldh, y, ldy, qws, pool);
}

std::size_t ffn_workspace_bytes(const Linear& l1, const Linear& l2, int m, int threads) {
  if (!fusable(l1, l2)) return 0;
  return kernels::qffn_workspace_bytes(l1.qw.isa, m, l1.in, l1.out, l2.out, threads);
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
