#include "pointact/kernels/attention.h"

#include "ukernels.h"

namespace pointact::kernels {
namespace {

bool valid(const AttentionShape& s) {
  return s.num_queries >= 1 && s.num_queries <= kMaxAttentionQueries && s.num_keys >= 1 &&
         s.num_keys <= kMaxAttentionKeys && s.num_heads >= 1 && s.head_dim >= 1 && s.ldq >= s.num_heads * s.head_dim &&
         s.ldk >= s.num_heads * s.head_dim && s.ldv >= s.num_heads * s.head_dim && s.ldo >= s.num_heads * s.head_dim;
}

}  // namespace

std::size_t attention_scratch_floats(const AttentionShape& shape) {
  // Scores [num_queries][keys], then the head's keys transposed [head_dim][keys], keys padded to the
  // score loop's register block.
  const int keys = (shape.num_keys + internal::kAttnKeyBlock - 1) / internal::kAttnKeyBlock * internal::kAttnKeyBlock;
  return static_cast<std::size_t>(shape.num_queries + shape.head_dim) * keys;
}

bool attention(const AttentionShape& shape, const float* q, const float* k, const float* v,
               const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool, Isa isa) {
  if (!valid(shape)) return false;
  // The GEMMs are guarded by their packed weights; here the caller names the ISA, so check it.
  static const IsaSupport support = detect_isa_support();
  if (!support.has(isa)) return false;
  internal::AttentionJob job{&shape, q, k, v, key_mask, scale, out, scratch, attention_scratch_floats(shape)};
  parallel_run(pool, shape.num_heads, internal::ekernel(isa)->attention_head, &job);
  return true;
}

}  // namespace pointact::kernels
