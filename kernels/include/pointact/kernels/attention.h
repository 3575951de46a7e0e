// Scaled-dot-product attention in fp32 for the action heads: ≤ 64 queries over ≤ 1024 keys, multi-head
// (GR00T's DiT) or grouped-query with several query heads per KV head (π0.5's Gemma expert), optional
// boolean key mask. Allocation-free: the caller passes the score scratch.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::kernels {

inline constexpr int kMaxAttentionQueries = 64;
inline constexpr int kMaxAttentionKeys = 1024;

struct AttentionShape {
  int num_queries = 0;  ///< ≤ kMaxAttentionQueries
  int num_keys = 0;     ///< ≤ kMaxAttentionKeys
  int num_heads = 0;
  int head_dim = 0;                        ///< any; 48 and 64 in the GR00T head, 256 in π0.5's
  int ldq = 0, ldk = 0, ldv = 0, ldo = 0;  ///< row strides in floats (head h starts at column h·head_dim)
  /// KV heads (0: num_heads). Query head h reads KV head h / (num_heads / num_kv_heads), whose K and V
  /// start at column (that index)·head_dim; num_heads must be a multiple.
  int num_kv_heads = 0;
};

/// Scratch floats per thread: (query heads per KV head × num_queries + head_dim) × num_keys, keys
/// rounded up to 64.
std::size_t attention_scratch_floats(const AttentionShape& shape);

/// out = softmax(q kᵀ · scale, masked) v per head. key_mask[j] = 0 excludes key j (nullptr: all keys);
/// a query whose keys are all masked gets zeros. `scratch`: attention_scratch_floats × pool threads.
/// Returns false (and writes nothing) on an invalid shape or an `isa` this CPU lacks. `isa` picks the compilation
/// (every ISA gives the same bits; wider vectors are faster).
bool attention(const AttentionShape& shape, const float* q, const float* k, const float* v,
               const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool,
               Isa isa = Isa::kScalar);

/// attention() with K given transposed by the caller, for keys reused across calls (π0.5's prefix KV
/// cache). Per KV head, `kt_blocks` blocks of 32 keys, each block [head_dim][32] contiguous: element c of
/// key j of KV head g is kt[attention_kt_index(head_dim, kt_blocks, g, j, c)]. kt_blocks ≥
/// attention_kt_blocks(num_keys); the slots of keys from num_keys to the end of their block must hold
/// finite values (zeros). The per-call transpose is skipped; masked keys' scores are computed and dropped.
/// Same bits as attention().
bool attention_kt(const AttentionShape& shape, const float* q, const float* kt, int kt_blocks, const float* v,
                  const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool,
                  Isa isa = Isa::kScalar);
/// Blocks of 32 keys that `num_keys` keys fill.
int attention_kt_blocks(int num_keys);
/// Where element c of key j of KV head g sits in attention_kt's layout.
std::size_t attention_kt_index(int head_dim, int kt_blocks, int kv_head, int key, int c);

}  // namespace pointact::kernels
