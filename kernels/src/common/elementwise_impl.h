// Internal: the activation loops, qgemm's float epilogue, the row norms, the per-head attention routine and
// its key transposition as inline code that every ISA file compiles with its own flags (GCC only vectorises the
// exp-based loops well with the target's full vector width: measured 6.5 ns per GELU element with SSE2, 3.0 with AVX2,
// 0.44 with AVX-512). The source is the same on every path and uses only +, ×, / and exact bit operations in a fixed
// order, with contraction off, so every ISA produces bit-identical results.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "math_approx.h"
#include "ukernels.h"
#include "unroll.h"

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

// In the ISA's compilation rather than the driver's baseline one: with SSE2's 4-wide loops the epilogue was
// a tenth of an M = 17 GEMM whose weights stream from DRAM (no prefetch is issued while it runs), measured
// on the AMD EPYC of bench/README. One pass per row, in the order of the scalar reference.
static inline void q_epilogue_impl(const QPanelOut& o) {
  const float* __restrict sw = o.col_scale;
  for (int r = 0; r < o.rows; ++r) {
    const std::int32_t* __restrict ar = o.acc + static_cast<std::size_t>(r) * o.acc_stride;
    float* __restrict yr = o.y + static_cast<std::size_t>(r) * o.ld_y;
    const float sa = o.row_scale[r];
    // Branch-free loops (the offset and the bias outside them) so each vectorises.
    if (o.col_sum != nullptr) {
      const std::int32_t* __restrict cs = o.col_sum;
      for (int c = 0; c < o.cols; ++c) yr[c] = static_cast<float>(ar[c] - 128 * cs[c]) * sa * sw[c];
    } else {
      for (int c = 0; c < o.cols; ++c) yr[c] = static_cast<float>(ar[c]) * sa * sw[c];
    }
    if (o.bias != nullptr) {
      const float* __restrict b = o.bias;
      for (int c = 0; c < o.cols; ++c) yr[c] = yr[c] + b[c];
    }
    activate_impl(o.act, yr, static_cast<std::size_t>(o.cols));
  }
}

// 16 floats as one value: element-wise IEEE ×/+ (no contraction), so the bits equal the scalar loop's on
// every ISA. With AVX-512 one GCC vector (a zmm); elsewhere a struct of the ISA's own vectors (two ymm,
// four xmm or four NEON registers) with the same operators: GCC lowered a 64-byte vector type for
// narrower ISAs through the stack, one scalar store per lane of every broadcast, which made the
// attention 20-26× slower with AVX2, SSE2 or NEON than with AVX-512 (17 queries × 76 keys × 32 heads
// on the AMD EPYC of bench/README: 3.0 ms against 0.12). Only ever passed to and returned from static
// inline helpers (an out-of-line call's argument ABI would differ per ISA). The struct and its constants
// live in an anonymous namespace: each ISA file defines them differently (one definition per file).
#if defined(__AVX512F__)
typedef float Vec16 __attribute__((vector_size(64), aligned(4)));
static inline Vec16 splat16(float x) { return Vec16{} + x; }
static inline Vec16 load16(const float* p) {
  Vec16 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
static inline void store16(float* p, const Vec16& v) { std::memcpy(p, &v, sizeof v); }
#else
namespace {
#if defined(__AVX__)
typedef float VecPart __attribute__((vector_size(32)));
typedef std::int32_t VecPartI __attribute__((vector_size(32)));
#else
typedef float VecPart __attribute__((vector_size(16)));
typedef std::int32_t VecPartI __attribute__((vector_size(16)));
#endif
inline constexpr int kVecParts = 64 / static_cast<int>(sizeof(VecPart));
inline constexpr int kPartLanes = 16 / kVecParts;
struct Vec16 {
  VecPart p[kVecParts];
  Vec16& operator+=(const Vec16& o) {
    unroll<kVecParts>([&](auto i) { p[i] += o.p[i]; });
    return *this;
  }
  Vec16& operator*=(float s) {
    unroll<kVecParts>([&](auto i) { p[i] *= s; });
    return *this;
  }
};
static inline Vec16 operator*(float s, const Vec16& v) {
  Vec16 r;
  unroll<kVecParts>([&](auto i) { r.p[i] = s * v.p[i]; });
  return r;
}
static inline Vec16 splat16(float x) {
  Vec16 r;
  unroll<kVecParts>([&](auto i) { r.p[i] = VecPart{} + x; });
  return r;
}
// Part by part, unrolled (unroll.h): a memcpy of the whole struct, or a loop over the parts, went through
// the stack.
static inline Vec16 load16(const float* p) {
  Vec16 v;
  unroll<kVecParts>([&](auto i) { std::memcpy(&v.p[i], p + i * kPartLanes, sizeof v.p[i]); });
  return v;
}
static inline void store16(float* p, const Vec16& v) {
  unroll<kVecParts>([&](auto i) { std::memcpy(p + i * kPartLanes, &v.p[i], sizeof v.p[i]); });
}
}  // namespace
#endif

// Row reductions over 16 lane-wise partial sums, the tail into lanes 0, 1, … and the lanes folded pairwise
// (8, 4, 2, 1): a fixed order, so every ISA gets the same bits. Plain arrays: GCC's lowering of a 64-byte
// vector type for AVX2 spilled it through the stack (twice the baseline's time).
// A strict-order scalar sum is one dependent add per element; the same 16 lanes compiled for the
// baseline (SSE2) still took 21 µs per 17 × 1536 layer norm, 3 % of the head's chunk on the AMD EPYC of
// bench/README.
static inline float fold16(float* acc) {
  for (int w = 8; w > 0; w /= 2) {
    for (int l = 0; l < w; ++l) acc[l] += acc[l + w];
  }
  return acc[0];
}

static inline float row_sum16(const float* x, int n) {
  float acc[16] = {};
  int c = 0;
  for (; c + 16 <= n; c += 16) {
    for (int l = 0; l < 16; ++l) acc[l] += x[c + l];
  }
  for (int l = 0; c < n; ++c, ++l) acc[l] += x[c];
  return fold16(acc);
}

static inline float row_sq_dev16(const float* x, int n, float mean) {
  float acc[16] = {};
  int c = 0;
  for (; c + 16 <= n; c += 16) {
    for (int l = 0; l < 16; ++l) {
      const float dv = x[c + l] - mean;
      acc[l] += dv * dv;
    }
  }
  for (int l = 0; c < n; ++c, ++l) {
    const float dv = x[c] - mean;
    acc[l] += dv * dv;
  }
  return fold16(acc);
}

static inline void layer_norm_impl(const float* x, int m, int n, int ldx, const float* gamma, const float* beta,
                                   float eps, float* y, int ldy) {
  for (int r = 0; r < m; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    float* yr = y + static_cast<std::size_t>(r) * ldy;  // may be x (in place)
    const float mean = row_sum16(xr, n) / static_cast<float>(n);
    const float sq = row_sq_dev16(xr, n, mean);
    const float inv = 1.0f / std::sqrt(sq / static_cast<float>(n) + eps);
    // (x − mean) · inv (· gamma) + (beta or +0: the +0 turns −0 into +0, as the order always has), one
    // branch-free loop per case: GCC if-converted a beta test inside the loop into per-element masks.
    const float* g = gamma;
    const float* b = beta;
    if (g != nullptr && b != nullptr) {
      for (int c = 0; c < n; ++c) yr[c] = (xr[c] - mean) * inv * g[c] + b[c];
    } else if (g != nullptr) {
      for (int c = 0; c < n; ++c) yr[c] = (xr[c] - mean) * inv * g[c] + 0.0f;
    } else if (b != nullptr) {
      for (int c = 0; c < n; ++c) yr[c] = (xr[c] - mean) * inv + b[c];
    } else {
      for (int c = 0; c < n; ++c) yr[c] = (xr[c] - mean) * inv + 0.0f;
    }
  }
}

static inline void rms_norm_impl(const float* x, int m, int n, int ldx, float eps, float* y, int ldy) {
  for (int r = 0; r < m; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    float* yr = y + static_cast<std::size_t>(r) * ldy;  // may be x (in place)
    const float inv = 1.0f / std::sqrt(row_sq_dev16(xr, n, 0.0f) / static_cast<float>(n) + eps);
    for (int c = 0; c < n; ++c) yr[c] = xr[c] * inv;
  }
}

// vmx = max(vmx, v) lane-wise over the first `valid` lanes (the rest keep vmx): the softmax's row maximum.
// The largest lane of v, and v's lanes summed by halving (lane l + lane l + 8, then + 4, + 2, + 1): the
// same order on every ISA. The maximum is exact in any order.
#if defined(__AVX512F__)
typedef std::int32_t Vec16i __attribute__((vector_size(64), aligned(4)));
static inline void max_valid16(Vec16& vmx, const Vec16& v, int valid) {
  const Vec16i lane = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  vmx = ((lane < valid) & (v > vmx)) ? v : vmx;
}
static inline float max16(const Vec16& x) {
  Vec16 v = x;
  const Vec16 a = __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7);
  v = a > v ? a : v;
  const Vec16 b = __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3);
  v = b > v ? b : v;
  const Vec16 c = __builtin_shufflevector(v, v, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1);
  v = c > v ? c : v;
  return v[1] > v[0] ? v[1] : v[0];
}
static inline float sum16_pairwise(const Vec16& x) {
  Vec16 v = x;
  v = v + __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7);
  v = v + __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3);
  v = v + __builtin_shufflevector(v, v, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1);
  return v[0] + v[1];
}
#else
static inline void max_valid16(Vec16& vmx, const Vec16& v, int valid) {
  unroll<kVecParts>([&](auto i) {
    VecPartI lane;
    for (int l = 0; l < kPartLanes; ++l) lane[l] = i * kPartLanes + l;
    vmx.p[i] = ((lane < valid) & (v.p[i] > vmx.p[i])) ? v.p[i] : vmx.p[i];
  });
}
static inline float max16(const Vec16& v) {
  float a[16];
  std::memcpy(a, &v, sizeof a);
  float m = a[0];
  for (int l = 1; l < 16; ++l) m = a[l] > m ? a[l] : m;
  return m;
}
static inline float sum16_pairwise(const Vec16& v) {
  float a[16];
  std::memcpy(a, &v, sizeof a);
  return fold16(a);
}
#endif

// Eight key rows into eight consecutive slots of every dimension's row of the transposed keys
// (out[d · ld_out + i] = rows[i][d]), eight dimensions at a time through registers. One scalar store per
// element made the transposition a quarter of GR00T's cross-attention; this halves it (AMD EPYC, 122 keys:
// 182 → 158 µs per call on 1 thread).
// A copy, so every ISA still gives the same bits.
typedef float Vec8 __attribute__((vector_size(32), aligned(4)));
static inline void transpose_keys8(const float* const* rows, int dh, float* __restrict out, int ld_out) {
  int d0 = 0;
  for (; d0 + 8 <= dh; d0 += 8) {
    Vec8 r0, r1, r2, r3, r4, r5, r6, r7;
    std::memcpy(&r0, rows[0] + d0, sizeof r0);
    std::memcpy(&r1, rows[1] + d0, sizeof r1);
    std::memcpy(&r2, rows[2] + d0, sizeof r2);
    std::memcpy(&r3, rows[3] + d0, sizeof r3);
    std::memcpy(&r4, rows[4] + d0, sizeof r4);
    std::memcpy(&r5, rows[5] + d0, sizeof r5);
    std::memcpy(&r6, rows[6] + d0, sizeof r6);
    std::memcpy(&r7, rows[7] + d0, sizeof r7);
    // Pairs of rows interleaved, then pairs of pairs, then the 128-bit halves: column c of the block.
    const Vec8 t0 = __builtin_shufflevector(r0, r1, 0, 8, 1, 9, 4, 12, 5, 13);
    const Vec8 t1 = __builtin_shufflevector(r0, r1, 2, 10, 3, 11, 6, 14, 7, 15);
    const Vec8 t2 = __builtin_shufflevector(r2, r3, 0, 8, 1, 9, 4, 12, 5, 13);
    const Vec8 t3 = __builtin_shufflevector(r2, r3, 2, 10, 3, 11, 6, 14, 7, 15);
    const Vec8 t4 = __builtin_shufflevector(r4, r5, 0, 8, 1, 9, 4, 12, 5, 13);
    const Vec8 t5 = __builtin_shufflevector(r4, r5, 2, 10, 3, 11, 6, 14, 7, 15);
    const Vec8 t6 = __builtin_shufflevector(r6, r7, 0, 8, 1, 9, 4, 12, 5, 13);
    const Vec8 t7 = __builtin_shufflevector(r6, r7, 2, 10, 3, 11, 6, 14, 7, 15);
    const Vec8 u0 = __builtin_shufflevector(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13);
    const Vec8 u1 = __builtin_shufflevector(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15);
    const Vec8 u2 = __builtin_shufflevector(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13);
    const Vec8 u3 = __builtin_shufflevector(t1, t3, 2, 3, 10, 11, 6, 7, 14, 15);
    const Vec8 u4 = __builtin_shufflevector(t4, t6, 0, 1, 8, 9, 4, 5, 12, 13);
    const Vec8 u5 = __builtin_shufflevector(t4, t6, 2, 3, 10, 11, 6, 7, 14, 15);
    const Vec8 u6 = __builtin_shufflevector(t5, t7, 0, 1, 8, 9, 4, 5, 12, 13);
    const Vec8 u7 = __builtin_shufflevector(t5, t7, 2, 3, 10, 11, 6, 7, 14, 15);
    const Vec8 cols[8] = {__builtin_shufflevector(u0, u4, 0, 1, 2, 3, 8, 9, 10, 11),
                          __builtin_shufflevector(u1, u5, 0, 1, 2, 3, 8, 9, 10, 11),
                          __builtin_shufflevector(u2, u6, 0, 1, 2, 3, 8, 9, 10, 11),
                          __builtin_shufflevector(u3, u7, 0, 1, 2, 3, 8, 9, 10, 11),
                          __builtin_shufflevector(u0, u4, 4, 5, 6, 7, 12, 13, 14, 15),
                          __builtin_shufflevector(u1, u5, 4, 5, 6, 7, 12, 13, 14, 15),
                          __builtin_shufflevector(u2, u6, 4, 5, 6, 7, 12, 13, 14, 15),
                          __builtin_shufflevector(u3, u7, 4, 5, 6, 7, 12, 13, 14, 15)};
    for (int c = 0; c < 8; ++c) std::memcpy(out + static_cast<std::size_t>(d0 + c) * ld_out, &cols[c], sizeof cols[c]);
  }
  for (; d0 < dh; ++d0) {
    for (int i = 0; i < 8; ++i) out[static_cast<std::size_t>(d0) * ld_out + i] = rows[i][d0];
  }
}

// Attention over the unmasked keys (in key order): scores s[t] = (Σ_d q[d]·k[t][d]) · scale, the sum in d
// order, 32 keys at a time from a transposed copy of the keys (built here over the attended keys only, or
// the caller's cached one, whose masked keys' scores are computed and dropped: a non-finite masked key
// would only spoil its own dropped score), so the accumulators stay in registers with no horizontal sums;
// then softmax and out = Σ_j p[j]·v[key j] over the attended keys in key order.
// Task `task` of an attention call: KV head g = task / parts and one contiguous part of the rows of its
// group (the group's query heads × queries, head-major), so that one KV head shared by many query heads
// (GQA) is transposed once per part and its rows still spread over the pool.
// Loops run key block outermost and two rows at a time: a block of K (transposed) or V is loaded once
// for every row of the part while it sits in L1/L2. π0.5's expert (400 rows over 850 keys of 256) read
// all of K and V once per row before, 0.7 GB per layer and step. Every score is still
// Σ_d q[d]·k[d] in d order from 0, and every output element Σ_t p[t]·v[t][d] in key order from 0, so
// every split, blocking and ISA gives the same bits.
// Four rows per pass where 8 accumulators and 2 loads fit the vector registers (AVX-512: 32 of 512 bits);
// two elsewhere. Static: each ISA's file has its own value. The blocking changes no element's operations, only how
// often K and V are loaded.
#if defined(__AVX512F__)
static constexpr bool kQuadRows = true;
#else
static constexpr bool kQuadRows = false;
#endif

static inline void attention_head_impl(const AttentionJob& j, int task, int thread) {
  const AttentionShape& s = *j.shape;
  const int dh = s.head_dim, nq = s.num_queries;
  const int g = task / j.parts, part = task % j.parts;
  const int rows = j.group * nq;
  const int r0 = rows * part / j.parts, r1 = rows * (part + 1) / j.parts, nr = r1 - r0;
  int keys[kMaxAttentionKeys];
  int nk = 0;
  for (int t = 0; t < s.num_keys; ++t) {
    if (j.mask == nullptr || j.mask[t] != 0) keys[nk++] = t;
  }
  const int nkp = (s.num_keys + kAttnKeyBlock - 1) / kAttnKeyBlock * kAttnKeyBlock;  // the scratch's stride
  constexpr int kB = kAttnKtBlock;                                                   // keys per score block
  // K transposed in blocks of 32 keys, each block [dh][32] contiguous (the score loop reads it in order):
  // the caller's (every key, masked ones too: their scores are computed and dropped), or built here over
  // the attended keys only.
  const bool given = j.kt != nullptr;
  const int nkb = ((given ? s.num_keys : nk) + kB - 1) / kB * kB;  // keys the score blocks cover
  // __restrict: scores, the transposed keys and the inputs never overlap.
  float* __restrict scores = j.scratch + j.scratch_stride * static_cast<std::size_t>(thread);
  const std::size_t block = static_cast<std::size_t>(dh) * kB;  // floats per block of keys
  const float* __restrict kt = given ? j.kt + static_cast<std::size_t>(g) * j.kt_blocks * block : nullptr;
  if (!given) {
    float* __restrict built = scores + static_cast<std::size_t>(nr) * nkp;  // [nkb / 32][dh][32]
    for (int t = nk; t < nkb; ++t) {
      for (int d = 0; d < dh; ++d) built[(t / kB) * block + static_cast<std::size_t>(d) * kB + t % kB] = 0.0f;
    }
    int t8 = 0;
    for (; t8 + 8 <= nk; t8 += 8) {
      const float* kr[8];
      for (int i = 0; i < 8; ++i) kr[i] = j.k + static_cast<std::size_t>(keys[t8 + i]) * s.ldk + g * dh;
      transpose_keys8(kr, dh, built + (t8 / kB) * block + t8 % kB, kB);
    }
    for (int t = t8; t < nk; ++t) {
      const float* __restrict kr = j.k + static_cast<std::size_t>(keys[t]) * s.ldk + g * dh;
      float* __restrict col = built + (t / kB) * block + t % kB;
      for (int d = 0; d < dh; ++d) col[static_cast<std::size_t>(d) * kB] = kr[d];
    }
    kt = built;
  }
  auto q_row = [&](int r) {
    const int h = g * j.group + r / nq, i = r % nq;
    return j.q + static_cast<std::size_t>(i) * s.ldq + h * dh;
  };
  auto out_row = [&](int r) {
    const int h = g * j.group + r / nq, i = r % nq;
    return j.out + static_cast<std::size_t>(i) * s.ldo + h * dh;
  };
  if (nk == 0) {  // every key masked: defined as zeros
    for (int r = r0; r < r1; ++r) {
      float* __restrict o = out_row(r);
      for (int d = 0; d < dh; ++d) o[d] = 0;
    }
    return;
  }
  // Scores: per block of 32 keys, rows four at a time where the registers hold them (AVX-512: 8
  // accumulators), then in pairs (named accumulators: GCC keeps arrays of vectors in memory).
  for (int t0 = 0; t0 < nkb; t0 += kB) {
    int r = r0;
    for (; kQuadRows && r + 4 <= r1; r += 4) {
      const float* __restrict qa = q_row(r);
      const float* __restrict qb = q_row(r + 1);
      const float* __restrict qc = q_row(r + 2);
      const float* __restrict qe = q_row(r + 3);
      Vec16 a0 = {}, a1 = {}, b0 = {}, b1 = {}, c0 = {}, c1 = {}, e0 = {}, e1 = {}, k0, k1;
      const float* kb = kt + (t0 / kB) * block;
      for (int d = 0; d < dh; ++d) {
        const float* kd = kb + static_cast<std::size_t>(d) * kB;
        k0 = load16(kd);
        k1 = load16(kd + 16);
        a0 += qa[d] * k0;
        a1 += qa[d] * k1;
        b0 += qb[d] * k0;
        b1 += qb[d] * k1;
        c0 += qc[d] * k0;
        c1 += qc[d] * k1;
        e0 += qe[d] * k0;
        e1 += qe[d] * k1;
      }
      float* sa = scores + static_cast<std::size_t>(r - r0) * nkp + t0;
      store16(sa, a0);
      store16(sa + 16, a1);
      store16(sa + nkp, b0);
      store16(sa + nkp + 16, b1);
      store16(sa + 2 * nkp, c0);
      store16(sa + 2 * nkp + 16, c1);
      store16(sa + 3 * nkp, e0);
      store16(sa + 3 * nkp + 16, e1);
    }
    for (; r + 2 <= r1; r += 2) {
      const float* __restrict qa = q_row(r);
      const float* __restrict qb = q_row(r + 1);
      Vec16 a0 = {}, a1 = {}, b0 = {}, b1 = {}, k0, k1;
      const float* kb = kt + (t0 / kB) * block;
      for (int d = 0; d < dh; ++d) {
        const float* kd = kb + static_cast<std::size_t>(d) * kB;
        k0 = load16(kd);
        k1 = load16(kd + 16);
        a0 += qa[d] * k0;
        a1 += qa[d] * k1;
        b0 += qb[d] * k0;
        b1 += qb[d] * k1;
      }
      float* sa = scores + static_cast<std::size_t>(r - r0) * nkp + t0;
      float* sb = sa + nkp;
      store16(sa, a0);
      store16(sa + 16, a1);
      store16(sb, b0);
      store16(sb + 16, b1);
    }
    for (; r < r1; ++r) {
      const float* __restrict qa = q_row(r);
      Vec16 a0 = {}, a1 = {}, k0, k1;
      const float* kb = kt + (t0 / kB) * block;
      for (int d = 0; d < dh; ++d) {
        const float* kd = kb + static_cast<std::size_t>(d) * kB;
        k0 = load16(kd);
        k1 = load16(kd + 16);
        a0 += qa[d] * k0;
        a1 += qa[d] * k1;
      }
      float* sa = scores + static_cast<std::size_t>(r - r0) * nkp + t0;
      store16(sa, a0);
      store16(sa + 16, a1);
    }
  }
  for (int r = 0; r < nr; ++r) {
    float* __restrict si = scores + static_cast<std::size_t>(r) * nkp;
    if (given) {
      for (int t = 0; t < nk; ++t) si[t] = si[keys[t]];  // the attended keys' scores, in order (keys[t] >= t)
    }
    // The maximum and the sum lane-wise over blocks of 16 keys, then across the lanes in a fixed order:
    // one scalar chain of vmaxss / vaddss per row was a third of GR00T's cross-attention (122 keys).
    // The maximum is exact in any order; the sum's order is fixed here, the same on every ISA. The scale,
    // the exponentials and the normalisation run over whole vectors up to the next 16 keys: the score
    // loop wrote every slot of its 32-key blocks, and what the slots past nk hold is never used (their
    // scalar tails were a third of the softmax at GR00T's 46 and 76 keys).
    constexpr float kNegInf = -std::numeric_limits<float>::infinity();
    const int nk16 = nk / 16 * 16, nk16up = (nk + 15) / 16 * 16;
    Vec16 vmx = splat16(kNegInf);
    for (int t = 0; t < nk16up; t += 16) {
      Vec16 v = load16(si + t);
      v *= j.scale;
      store16(si + t, v);
      max_valid16(vmx, v, nk - t);
    }
    const float mx = max16(vmx);
    for (int t = 0; t < nk16up; ++t) si[t] = exp_approx(si[t] - mx);
    Vec16 vsum = {};
    for (int t = 0; t < nk16; t += 16) {
      Vec16 v = load16(si + t);
      vsum += v;
    }
    float sum = sum16_pairwise(vsum);
    for (int t = nk16; t < nk; ++t) sum += si[t];
    const float inv = 1.0f / sum;
    for (int t = 0; t < nk16up; ++t) si[t] *= inv;
    float* __restrict o = out_row(r0 + r);
    for (int d = 0; d < dh; ++d) o[d] = 0;  // the outputs accumulate in place, block by block of keys
  }
  // out[d] += p[t]·v[key t][d] per block of 64 keys (its V stays in cache for every row), rows in pairs,
  // 32 columns per register pair, then 16, then single columns.
  const float* __restrict vg = j.v + g * dh;  // the group's values: column g · dh of every key row
  constexpr int kVB = 64;
  for (int t0 = 0; t0 < nk; t0 += kVB) {
    const int t1 = t0 + kVB < nk ? t0 + kVB : nk;
    int r = r0;
    for (; kQuadRows && r + 4 <= r1; r += 4) {
      const float* __restrict pa = scores + static_cast<std::size_t>(r - r0) * nkp;
      const float* __restrict pb = pa + nkp;
      const float* __restrict pc = pb + nkp;
      const float* __restrict pe = pc + nkp;
      float* __restrict oa = out_row(r);
      float* __restrict ob = out_row(r + 1);
      float* __restrict oc = out_row(r + 2);
      float* __restrict oe = out_row(r + 3);
      int d0 = 0;
      for (; d0 + 32 <= dh; d0 += 32) {
        Vec16 a0, a1, b0, b1, c0, c1, e0, e1, v0, v1;
        a0 = load16(oa + d0);
        a1 = load16(oa + d0 + 16);
        b0 = load16(ob + d0);
        b1 = load16(ob + d0 + 16);
        c0 = load16(oc + d0);
        c1 = load16(oc + d0 + 16);
        e0 = load16(oe + d0);
        e1 = load16(oe + d0 + 16);
        for (int t = t0; t < t1; ++t) {
          const float* vt = vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0;
          v0 = load16(vt);
          v1 = load16(vt + 16);
          a0 += pa[t] * v0;
          a1 += pa[t] * v1;
          b0 += pb[t] * v0;
          b1 += pb[t] * v1;
          c0 += pc[t] * v0;
          c1 += pc[t] * v1;
          e0 += pe[t] * v0;
          e1 += pe[t] * v1;
        }
        store16(oa + d0, a0);
        store16(oa + d0 + 16, a1);
        store16(ob + d0, b0);
        store16(ob + d0 + 16, b1);
        store16(oc + d0, c0);
        store16(oc + d0 + 16, c1);
        store16(oe + d0, e0);
        store16(oe + d0 + 16, e1);
      }
      for (; d0 + 16 <= dh; d0 += 16) {  // GR00T's head_dim 48: one block of 16 after the 32
        Vec16 a0, b0, c0, e0, v0;
        a0 = load16(oa + d0);
        b0 = load16(ob + d0);
        c0 = load16(oc + d0);
        e0 = load16(oe + d0);
        for (int t = t0; t < t1; ++t) {
          v0 = load16(vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0);
          a0 += pa[t] * v0;
          b0 += pb[t] * v0;
          c0 += pc[t] * v0;
          e0 += pe[t] * v0;
        }
        store16(oa + d0, a0);
        store16(ob + d0, b0);
        store16(oc + d0, c0);
        store16(oe + d0, e0);
      }
      for (; d0 < dh; ++d0) {  // columns past the last 16
        float a = oa[d0], b = ob[d0], c = oc[d0], e = oe[d0];
        for (int t = t0; t < t1; ++t) {
          const float v = vg[static_cast<std::size_t>(keys[t]) * s.ldv + d0];
          a += pa[t] * v;
          b += pb[t] * v;
          c += pc[t] * v;
          e += pe[t] * v;
        }
        oa[d0] = a;
        ob[d0] = b;
        oc[d0] = c;
        oe[d0] = e;
      }
    }
    for (; r + 2 <= r1; r += 2) {
      const float* __restrict pa = scores + static_cast<std::size_t>(r - r0) * nkp;
      const float* __restrict pb = pa + nkp;
      float* __restrict oa = out_row(r);
      float* __restrict ob = out_row(r + 1);
      int d0 = 0;
      for (; d0 + 32 <= dh; d0 += 32) {
        Vec16 a0, a1, b0, b1, v0, v1;
        a0 = load16(oa + d0);
        a1 = load16(oa + d0 + 16);
        b0 = load16(ob + d0);
        b1 = load16(ob + d0 + 16);
        for (int t = t0; t < t1; ++t) {
          const float* vt = vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0;
          v0 = load16(vt);
          v1 = load16(vt + 16);
          a0 += pa[t] * v0;
          a1 += pa[t] * v1;
          b0 += pb[t] * v0;
          b1 += pb[t] * v1;
        }
        store16(oa + d0, a0);
        store16(oa + d0 + 16, a1);
        store16(ob + d0, b0);
        store16(ob + d0 + 16, b1);
      }
      for (; d0 + 16 <= dh; d0 += 16) {
        Vec16 a0, b0, v0;
        a0 = load16(oa + d0);
        b0 = load16(ob + d0);
        for (int t = t0; t < t1; ++t) {
          v0 = load16(vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0);
          a0 += pa[t] * v0;
          b0 += pb[t] * v0;
        }
        store16(oa + d0, a0);
        store16(ob + d0, b0);
      }
      for (; d0 < dh; ++d0) {
        float a = oa[d0], b = ob[d0];
        for (int t = t0; t < t1; ++t) {
          const float v = vg[static_cast<std::size_t>(keys[t]) * s.ldv + d0];
          a += pa[t] * v;
          b += pb[t] * v;
        }
        oa[d0] = a;
        ob[d0] = b;
      }
    }
    for (; r < r1; ++r) {
      const float* __restrict pa = scores + static_cast<std::size_t>(r - r0) * nkp;
      float* __restrict oa = out_row(r);
      int d0 = 0;
      for (; d0 + 16 <= dh; d0 += 16) {
        Vec16 a0, v0;
        a0 = load16(oa + d0);
        for (int t = t0; t < t1; ++t) {
          v0 = load16(vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0);
          a0 += pa[t] * v0;
        }
        store16(oa + d0, a0);
      }
      for (; d0 < dh; ++d0) {
        float a = oa[d0];
        for (int t = t0; t < t1; ++t) a += pa[t] * vg[static_cast<std::size_t>(keys[t]) * s.ldv + d0];
        oa[d0] = a;
      }
    }
  }
}

// A task of an attention call, as the pool runs it.
static inline void attention_head_task(void* ctx, int task, int thread) {
  attention_head_impl(*static_cast<const AttentionJob*>(ctx), task, thread);
}

// The including file's compilation of every routine above: they are static inline, so each ISA file's
// table points at its own copies, built with its flags.
static constexpr ElementwiseKernel kElementwiseThisFile = {activate_impl, attention_head_task, q_epilogue_impl,
                                                           layer_norm_impl, rms_norm_impl};

}  // namespace pointact::kernels::internal
