#include "pointact/kernels/attention.h"

#include <algorithm>

#include "ukernels.h"

namespace pointact::kernels {
namespace {

int kv_heads(const AttentionShape& s) { return s.num_kv_heads == 0 ? s.num_heads : s.num_kv_heads; }

bool valid(const AttentionShape& s) {
  const int kv = kv_heads(s);
  return s.num_queries >= 1 && s.num_queries <= kMaxAttentionQueries && s.num_keys >= 1 &&
         s.num_keys <= kMaxAttentionKeys && s.num_heads >= 1 && s.head_dim >= 1 && kv >= 1 && kv <= s.num_heads &&
         s.num_heads % kv == 0 && s.ldq >= s.num_heads * s.head_dim && s.ldk >= kv * s.head_dim &&
         s.ldv >= kv * s.head_dim && s.ldo >= s.num_heads * s.head_dim;
}

}  // namespace

std::size_t attention_scratch_floats(const AttentionShape& shape) {
  // Scores [num_queries][keys], then the head's keys transposed [head_dim][keys], keys padded to the
  // score loop's register block.
  const int keys = (shape.num_keys + internal::kAttnKeyBlock - 1) / internal::kAttnKeyBlock * internal::kAttnKeyBlock;
  const int kv = kv_heads(shape) > 0 ? kv_heads(shape) : 1;
  return static_cast<std::size_t>(shape.num_heads / kv * shape.num_queries + shape.head_dim) * keys;
}

namespace {

struct StaticTasks {
  TaskFn fn;
  void* ctx;
  int tasks, threads;
};

void run_static_tasks(void* ctx, int chunk, int thread) {
  const StaticTasks& st = *static_cast<const StaticTasks*>(ctx);
  int begin = 0, end = 0;
  internal::chunk_range(st.tasks, chunk, st.threads, &begin, &end);
  for (int t = begin; t < end; ++t) st.fn(st.ctx, t, thread);
}

bool run(const AttentionShape& shape, const float* q, const float* k, const float* kt, int kt_blocks, const float* v,
         const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool, Isa isa) {
  if (!valid(shape)) return false;
  // The GEMMs are guarded by their packed weights; here the caller names the ISA, so check it.
  static const IsaSupport support = detect_isa_support();
  if (!support.has(isa)) return false;
  internal::AttentionJob job{&shape, q, k, v, key_mask, scale, out, scratch, attention_scratch_floats(shape)};
  job.kt = kt;
  job.kt_blocks = kt_blocks;
  const int kv = kv_heads(shape), threads = pool != nullptr ? pool->size() : 1;
  job.group = shape.num_heads / kv;
  // Fewer KV heads than threads (π0.5: one): split each group's rows so every thread has work.
  job.parts = kv < threads ? std::min((threads + kv - 1) / kv, job.group * shape.num_queries) : 1;
  // Each thread takes one contiguous run of tasks, the same on every call: the heads whose q (and, in
  // self-attention, k and v) columns the column-split GEMM before it wrote on that thread, so they are
  // read from that core's own cache rather than the other's.
  StaticTasks st{internal::ekernel(isa)->attention_head, &job, kv * job.parts, threads};
  if (st.tasks == 1) {
    st.fn(st.ctx, 0, 0);  // one task: no worker to wake
  } else {
    parallel_run_on_each(pool, run_static_tasks, &st);
  }
  return true;
}

}  // namespace

bool attention(const AttentionShape& shape, const float* q, const float* k, const float* v,
               const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool, Isa isa) {
  return run(shape, q, k, nullptr, 0, v, key_mask, scale, out, scratch, pool, isa);
}

bool attention_kt(const AttentionShape& shape, const float* q, const float* kt, int kt_blocks, const float* v,
                  const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool, Isa isa) {
  if (kt == nullptr || kt_blocks < attention_kt_blocks(shape.num_keys)) return false;
  return run(shape, q, nullptr, kt, kt_blocks, v, key_mask, scale, out, scratch, pool, isa);
}

int attention_kt_blocks(int num_keys) { return (num_keys + internal::kAttnKtBlock - 1) / internal::kAttnKtBlock; }

std::size_t attention_kt_index(int head_dim, int kt_blocks, int kv_head, int key, int c) {
  const std::size_t block = static_cast<std::size_t>(head_dim) * internal::kAttnKtBlock;
  return (static_cast<std::size_t>(kv_head) * kt_blocks + key / internal::kAttnKtBlock) * block +
         static_cast<std::size_t>(c) * internal::kAttnKtBlock + key % internal::kAttnKtBlock;
}

}  // namespace pointact::kernels
