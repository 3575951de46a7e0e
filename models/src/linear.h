// A packed linear layer of the head, y = x · Wᵀ + b with W canonical [out, in], in one of three numeric
// forms (fp32, W8A8, int8 weight-only), the store its packed weights live in, the converter's quantisation
// scheme and the one call that applies any of them.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/sgemm.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/kernels/wgemm.h"

namespace pointact::models {

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
using AlignedBytes = std::unique_ptr<unsigned char, FreeDeleter>;

/// n bytes (rounded up to 64, plus 64 of slack), 64-byte aligned and zeroed; null when out of memory.
AlignedBytes aligned_bytes(std::size_t n);

/// An anonymous mapping that unmaps its first `bytes` when released.
struct Unmap {
  std::size_t bytes = 0;
  void operator()(unsigned char* p) const;
};
using MappedBytes = std::unique_ptr<unsigned char, Unmap>;

/// Where one head's packed weights live: 64 MiB slabs, 2 MiB aligned and advised onto transparent huge
/// pages, handed out in load order, so a step's weights lie in about the order run() streams them. With
/// 4 KiB pages the streamed GEMMs lost a quarter of their DRAM bandwidth to page walks and to the hardware
/// prefetcher stopping at every page (bench/README.md, "The same machine, 2026-12-20, later").
/// Where the kernel gives no huge pages (THP off, memory fragmented) the store works the same, slower.
/// A slab's unused end is unmapped when the next slab opens and, for the last, by store_trim(): what
/// stays mapped (and what mlockall locks) is the packed weights plus under 4 KiB per slab.
struct WeightStore {
  std::vector<MappedBytes> slabs;
  unsigned char* next = nullptr;
  std::size_t left = 0;
};

/// n bytes (rounded up to 64, plus 64 of slack) from `store`, 64-byte aligned and zeroed; null when out of
/// memory. Lives as long as the store.
unsigned char* store_bytes(WeightStore* store, std::size_t n);

/// Unmaps the unused end of the last slab; call once the last linear is packed.
void store_trim(WeightStore* store);

/// Bytes the store keeps mapped.
std::size_t store_mapped_bytes(const WeightStore& store);

enum class Kind { kF32, kW8A8, kInt8WeightOnly };
struct Linear {
  Kind kind = Kind::kF32;
  kernels::PackedSWeights w;
  kernels::PackedQWeights qw;
  kernels::PackedWWeights ww;  ///< the packed weights point into the head's WeightStore
  int in = 0, out = 0;
  std::size_t packed_bytes = 0;  // what one application streams from memory
};

/// Symmetric per-output-channel int8: scale = max|w_row| / 127 (the converter's scheme, kernels.md §3).
void quantize_per_channel(const std::vector<float>& w, int out, int in, std::vector<std::int8_t>* q,
                          std::vector<float>* scale);

/// y[m][out] = act(x[m][in] · Wᵀ + b); false if a kernel refused its operands.
bool apply(const Linear& l, const float* x, int m, int ldx, float* y, int ldy, kernels::Activation act, void* qws,
           kernels::ThreadPool* pool);

/// x's rows quantised for the W8A8 linear `l` (its ISA and input width), so that several linears reading
/// one input quantise it once (every cross block's K and V read the same VL features). `buffer`:
/// kernels::qactivations_bytes(m, l.in). Only for W8A8 linears (check `l.kind`).
kernels::QActivations quantise_input(const Linear& l, const float* x, int m, int ldx, void* buffer);

/// apply() of a W8A8 linear to rows quantise_input() prepared for a linear of the same ISA and input
/// width; `scratch`: kernels::qgemm_scratch_bytes(m, threads). false if `l` is not W8A8 or `xq` does not
/// fit it.
bool apply_quantised(const Linear& l, const kernels::QActivations& xq, float* y, int ldy, kernels::Activation act,
                     void* scratch, kernels::ThreadPool* pool);

/// apply() of `l` to the x that apply(`previous`, x, m, …) has just run on with the same `qws`: when both are
/// W8A8 for one ISA and input width, on the rows that call quantised (still at the start of `qws`), so x is
/// quantised once for both (the same bytes; on a pool, one exchange of the rows between the threads instead
/// of two); otherwise apply() as usual.
bool apply_same_input(const Linear& l, const Linear& previous, const float* x, int m, int ldx, float* y, int ldy,
                      kernels::Activation act, void* qws, kernels::ThreadPool* pool);

/// The feed-forward pair h = act(l1(x)), y = l2(h): with both W8A8 for one ISA, kernels::qffn (the same bytes
/// as two apply() calls; on a pool one job in which h never crosses between the cores), else apply() twice.
/// `qws`: at least ffn_workspace_bytes() and what apply() needs for either linear.
bool apply_ffn(const Linear& l1, const Linear& l2, const float* x, int m, int ldx, float* h, int ldh, float* y, int ldy,
               kernels::Activation act, void* qws, kernels::ThreadPool* pool);
/// The workspace apply_ffn() needs for `m` rows on `threads` threads (0 when it runs as two apply() calls).
std::size_t ffn_workspace_bytes(const Linear& l1, const Linear& l2, int m, int threads);

/// Bytes one application of `l` streams (its packed weights).
std::size_t packed_bytes(kernels::Isa isa, const Linear& l);

}  // namespace pointact::models
