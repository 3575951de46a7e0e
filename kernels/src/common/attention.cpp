#include "pointact/kernels/attention.h"

#include <cmath>
#include <limits>

#include "math_approx.h"

namespace pointact::kernels {
namespace {

// Sum of a[i]·b[i] in 16 independent lanes, so the compiler vectorises it without reassociating
// (a plain running sum stays scalar under ISO floating-point rules).
float dot_product(const float* a, const float* b, int n) {
  float lanes[16] = {};
  int i = 0;
  for (; i + 16 <= n; i += 16) {
    for (int l = 0; l < 16; ++l) lanes[l] += a[i + l] * b[i + l];
  }
  for (; i < n; ++i) lanes[i & 15] += a[i] * b[i];
  float sum = 0;
  for (float l : lanes) sum += l;
  return sum;
}

struct AttnJob {
  const AttentionShape* s;
  const float *q, *k, *v;
  const std::uint8_t* mask;
  float scale;
  float* out;
  float* scratch;
  std::size_t scratch_stride;
};

void head_task(void* ctx, int h, int thread) {
  const AttnJob& j = *static_cast<const AttnJob*>(ctx);
  const AttentionShape& s = *j.s;
  const int dh = s.head_dim, nq = s.num_queries, nk = s.num_keys;
  float* scores = j.scratch + j.scratch_stride * thread;
  const float neg_inf = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < nq; ++i) {
    const float* qi = j.q + static_cast<std::size_t>(i) * s.ldq + h * dh;
    float* si = scores + static_cast<std::size_t>(i) * nk;
    float mx = neg_inf;
    for (int t = 0; t < nk; ++t) {
      if (j.mask != nullptr && j.mask[t] == 0) {
        si[t] = neg_inf;
        continue;
      }
      const float* kt = j.k + static_cast<std::size_t>(t) * s.ldk + h * dh;
      const float dot = dot_product(qi, kt, dh);
      si[t] = dot * j.scale;
      mx = si[t] > mx ? si[t] : mx;
    }
    float* oi = j.out + static_cast<std::size_t>(i) * s.ldo + h * dh;
    for (int d = 0; d < dh; ++d) oi[d] = 0;
    if (mx == neg_inf) continue;  // every key masked: defined as zeros
    float sum = 0;
    for (int t = 0; t < nk; ++t) {
      const float p = si[t] == neg_inf ? 0.0f : internal::exp_approx(si[t] - mx);
      si[t] = p;
      sum += p;
    }
    const float inv = 1.0f / sum;
    for (int t = 0; t < nk; ++t) {
      const float p = si[t] * inv;
      if (p == 0.0f) continue;
      const float* vt = j.v + static_cast<std::size_t>(t) * s.ldv + h * dh;
      for (int d = 0; d < dh; ++d) oi[d] += p * vt[d];
    }
  }
}

bool valid(const AttentionShape& s) {
  return s.num_queries >= 1 && s.num_queries <= kMaxAttentionQueries && s.num_keys >= 1 &&
         s.num_keys <= kMaxAttentionKeys && s.num_heads >= 1 && s.head_dim >= 1 &&
         s.ldq >= s.num_heads * s.head_dim && s.ldk >= s.num_heads * s.head_dim &&
         s.ldv >= s.num_heads * s.head_dim && s.ldo >= s.num_heads * s.head_dim;
}

}  // namespace

std::size_t attention_scratch_floats(const AttentionShape& shape) {
  return static_cast<std::size_t>(shape.num_queries) * shape.num_keys;
}

bool attention(const AttentionShape& shape, const float* q, const float* k, const float* v,
               const std::uint8_t* key_mask, float scale, float* out, float* scratch, ThreadPool* pool) {
  if (!valid(shape)) return false;
  AttnJob job{&shape, q, k, v, key_mask, scale, out, scratch, attention_scratch_floats(shape)};
  parallel_run(pool, shape.num_heads, head_task, &job);
  return true;
}

}  // namespace pointact::kernels
