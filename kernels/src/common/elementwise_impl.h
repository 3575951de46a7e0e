// Internal: the activation loops and the per-head attention routine as inline code that every ISA file
// compiles with its own flags (GCC only vectorises the exp-based loops well with the target's full vector
// width: measured 6.5 ns per GELU element with SSE2, 3.0 with AVX2, 0.44 with AVX-512). The source is the
// same on every path and uses only +, ×, / and exact bit operations in a fixed order, with contraction
// off, so every ISA produces bit-identical results.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "math_approx.h"
#include "ukernels.h"

namespace pointact::kernels::internal {

static inline void activate_impl(Activation act, float* x, std::size_t n) {
  switch (act) {
    case Activation::kNone:
      return;
    case Activation::kRelu:
      for (std::size_t i = 0; i < n; ++i) x[i] = x[i] > 0.0f ? x[i] : 0.0f;
      return;
    case Activation::kGeluTanh:
      for (std::size_t i = 0; i < n; ++i) x[i] = gelu_tanh_approx(x[i]);
      return;
    case Activation::kSilu:
      for (std::size_t i = 0; i < n; ++i) x[i] = silu_approx(x[i]);
      return;
  }
}

// 16 floats as one GCC vector value: element-wise IEEE ×/+ (no contraction), so the bits equal the scalar
// loop's on every ISA; it compiles to one zmm, two ymm, four xmm or four NEON registers.
// Never passed by value across a function boundary (the argument ABI would differ per ISA), hence
// memcpy in place rather than load/store helpers.
typedef float Vec16 __attribute__((vector_size(64), aligned(4)));

// One head over the unmasked keys only (in key order; masked keys never enter the arithmetic, so a
// non-finite padding token cannot leak in through 0 · inf): scores s[t] = (Σ_d q[d]·k[t][d]) · scale, the
// sum in d order, 64 keys at a time from a transposed, zero-padded copy of those keys (kᵀ[d][j] in
// scratch), so the accumulators stay in registers with no horizontal sums; then softmax and
// out = Σ_j p[j]·v[key j] in key order.
// Task `task` of an attention call: KV head g = task / parts and one contiguous part of the rows of its
// group (the group's query heads × queries, head-major), so that one KV head shared by many query heads
// (GQA) is transposed once per part and its rows still spread over the pool. Each row is computed the
// same way whatever the split: every split gives the same bits.
static inline void attention_head_impl(const AttentionJob& j, int task, int thread) {
  const AttentionShape& s = *j.shape;
  const int dh = s.head_dim, nq = s.num_queries;
  const int g = task / j.parts, part = task % j.parts;
  const int rows = j.group * nq;
  const int r0 = rows * part / j.parts, r1 = rows * (part + 1) / j.parts;
  int keys[kMaxAttentionKeys];
  int nk = 0;
  for (int t = 0; t < s.num_keys; ++t) {
    if (j.mask == nullptr || j.mask[t] != 0) keys[nk++] = t;
  }
  const int nkp = (s.num_keys + kAttnKeyBlock - 1) / kAttnKeyBlock * kAttnKeyBlock;  // the scratch's stride
  const int nkb = (nk + kAttnKeyBlock - 1) / kAttnKeyBlock * kAttnKeyBlock;          // blocks actually used
  // __restrict: scores, the transposed keys and the inputs never overlap.
  float* __restrict scores = j.scratch + j.scratch_stride * static_cast<std::size_t>(thread);
  float* __restrict kt = scores + static_cast<std::size_t>(r1 - r0) * nkp;  // [dh][nkp]
  for (int d = 0; d < dh; ++d) {
    float* __restrict row = kt + static_cast<std::size_t>(d) * nkp;
    for (int t = nk; t < nkb; ++t) row[t] = 0.0f;
  }
  for (int t = 0; t < nk; ++t) {
    const float* __restrict kr = j.k + static_cast<std::size_t>(keys[t]) * s.ldk + g * dh;
    for (int d = 0; d < dh; ++d) kt[static_cast<std::size_t>(d) * nkp + t] = kr[d];
  }
  const float* __restrict vg = j.v + g * dh;  // the group's values: column g · dh of every key row
  for (int r = r0; r < r1; ++r) {
    const int h = g * j.group + r / nq, i = r % nq;
    const float* __restrict qi = j.q + static_cast<std::size_t>(i) * s.ldq + h * dh;
    float* __restrict oi = j.out + static_cast<std::size_t>(i) * s.ldo + h * dh;
    if (nk == 0) {  // every key masked: defined as zeros
      for (int d = 0; d < dh; ++d) oi[d] = 0;
      continue;
    }
    float* __restrict si = scores + static_cast<std::size_t>(r - r0) * nkp;
    for (int t0 = 0; t0 < nkb; t0 += kAttnKeyBlock) {
      // Four named accumulators (not an array): GCC keeps arrays of vectors in memory.
      Vec16 a0 = {}, a1 = {}, a2 = {}, a3 = {}, k0, k1, k2, k3;
      for (int d = 0; d < dh; ++d) {
        const float qd = qi[d];
        const float* kd = kt + static_cast<std::size_t>(d) * nkp + t0;
        std::memcpy(&k0, kd, sizeof k0);
        std::memcpy(&k1, kd + 16, sizeof k1);
        std::memcpy(&k2, kd + 32, sizeof k2);
        std::memcpy(&k3, kd + 48, sizeof k3);
        a0 += qd * k0;
        a1 += qd * k1;
        a2 += qd * k2;
        a3 += qd * k3;
      }
      std::memcpy(si + t0, &a0, sizeof a0);
      std::memcpy(si + t0 + 16, &a1, sizeof a1);
      std::memcpy(si + t0 + 32, &a2, sizeof a2);
      std::memcpy(si + t0 + 48, &a3, sizeof a3);
    }
    float mx = -std::numeric_limits<float>::infinity();
    for (int t = 0; t < nk; ++t) {
      si[t] *= j.scale;
      mx = si[t] > mx ? si[t] : mx;
    }
    for (int t = 0; t < nk; ++t) si[t] = exp_approx(si[t] - mx);
    float sum = 0;
    for (int t = 0; t < nk; ++t) sum += si[t];
    const float inv = 1.0f / sum;
    for (int t = 0; t < nk; ++t) si[t] *= inv;
    // out[d] = Σ_j p[j]·v[key j][d], in key order: 16 columns per register, 3 registers at a time (head_dim 48).
    int d0 = 0;
    for (; d0 + 48 <= dh; d0 += 48) {
      Vec16 o0 = {}, o1 = {}, o2 = {}, v0, v1, v2;
      for (int t = 0; t < nk; ++t) {
        const float p = si[t];
        const float* vt = vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0;
        std::memcpy(&v0, vt, sizeof v0);
        std::memcpy(&v1, vt + 16, sizeof v1);
        std::memcpy(&v2, vt + 32, sizeof v2);
        o0 += p * v0;
        o1 += p * v1;
        o2 += p * v2;
      }
      std::memcpy(oi + d0, &o0, sizeof o0);
      std::memcpy(oi + d0 + 16, &o1, sizeof o1);
      std::memcpy(oi + d0 + 32, &o2, sizeof o2);
    }
    for (; d0 + 16 <= dh; d0 += 16) {
      Vec16 o = {};
      for (int t = 0; t < nk; ++t) {
        Vec16 v;
        std::memcpy(&v, vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0, sizeof v);
        o += si[t] * v;
      }
      std::memcpy(oi + d0, &o, sizeof o);
    }
    for (; d0 < dh; ++d0) {
      float o = 0;
      for (int t = 0; t < nk; ++t) o += si[t] * vg[static_cast<std::size_t>(keys[t]) * s.ldv + d0];
      oi[d0] = o;
    }
  }
}

}  // namespace pointact::kernels::internal
