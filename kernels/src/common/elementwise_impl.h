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

template <Activation kAct>
static inline float activate_one(float x) {
  if constexpr (kAct == Activation::kRelu) {
    return x > 0.0f ? x : 0.0f;
  } else if constexpr (kAct == Activation::kGeluTanh) {
    return gelu_tanh_approx(x);
  } else if constexpr (kAct == Activation::kSilu) {
    return silu_approx(x);
  } else {
    return x;
  }
}

static inline void activate_impl(Activation act, float* x, std::size_t n) {
  switch (act) {
    case Activation::kNone:
      return;
    case Activation::kRelu:
      for (std::size_t i = 0; i < n; ++i) x[i] = activate_one<Activation::kRelu>(x[i]);
      return;
    case Activation::kGeluTanh:
      for (std::size_t i = 0; i < n; ++i) x[i] = activate_one<Activation::kGeluTanh>(x[i]);
      return;
    case Activation::kSilu:
      for (std::size_t i = 0; i < n; ++i) x[i] = activate_one<Activation::kSilu>(x[i]);
      return;
  }
}

/// Columns per block of the epilogue: one vector with AVX-512, two with AVX2.
inline constexpr int kEpilogueBlock = 16;

template <Activation kAct>
static inline float exponent_of(float x) {
  if constexpr (kAct == Activation::kSilu) {
    return silu_exponent(x);
  } else {
    return gelu_tanh_exponent(x);
  }
}

// The activation of a block. GELU and SiLU take the exponentials in one loop and divide in another (the
// operations of gelu_tanh_approx / silu_approx). In one loop GCC 12 gave the exponential's clamped cases
// their own division, two vdivps per vector; -fno-tree-pre, which avoids the like in the portable and AVX2
// builds (kernels/CMakeLists.txt), is not set for AVX-512. An M = 17 GELU panel of 64 columns took 0.61 µs
// against 0.55 on the AMD EPYC of bench/README.
template <Activation kAct>
static inline void activate_block(float* v) {
  if constexpr (kAct == Activation::kGeluTanh || kAct == Activation::kSilu) {
    float e[kEpilogueBlock];
    for (int l = 0; l < kEpilogueBlock; ++l) e[l] = exp_approx(exponent_of<kAct>(v[l]));
    for (int l = 0; l < kEpilogueBlock; ++l) v[l] = over_one_plus(v[l], e[l]);
  } else {
    for (int l = 0; l < kEpilogueBlock; ++l) v[l] = activate_one<kAct>(v[l]);
  }
}

// One row: (acc − 128 · Σw) · row scale · column scale, + bias, then the activation, in that order on
// every ISA. Blocks of kEpilogueBlock columns computed in registers and stored once, then the last
// cols % kEpilogueBlock one by one. As three passes of run-time length per row (64 columns with AVX-512)
// the loops' set-up and the stores and reloads between the passes cost more than the arithmetic: on the
// AMD EPYC of bench/README an M = 17 panel without activation took 0.26 → 0.18 µs, and the head's chunk
// was 2.9–4.5 % faster on 2 threads (chunk-by-chunk A/B).
template <bool kOffset, bool kBias, Activation kAct>
static inline void q_epilogue_row(const std::int32_t* __restrict ar, const std::int32_t* __restrict cs, float sa,
                                  const float* __restrict sw, const float* __restrict b, float* __restrict yr,
                                  int cols) {
  auto scaled = [&](int col) {
    const float val = static_cast<float>(kOffset ? ar[col] - 128 * cs[col] : ar[col]) * sa * sw[col];
    return kBias ? val + b[col] : val;
  };
  int c = 0;
  for (; c + kEpilogueBlock <= cols; c += kEpilogueBlock) {
    float v[kEpilogueBlock];
    for (int l = 0; l < kEpilogueBlock; ++l) v[l] = scaled(c + l);
    activate_block<kAct>(v);
    std::memcpy(yr + c, v, sizeof v);
  }
  for (; c < cols; ++c) yr[c] = activate_one<kAct>(scaled(c));
}

template <bool kOffset, bool kBias, Activation kAct>
static inline void q_epilogue_rows(const QPanelOut& o) {
  for (int r = 0; r < o.rows; ++r) {
    q_epilogue_row<kOffset, kBias, kAct>(o.acc + static_cast<std::size_t>(r) * o.acc_stride, o.col_sum, o.row_scale[r],
                                         o.col_scale, o.bias, o.y + static_cast<std::size_t>(r) * o.ld_y, o.cols);
  }
}

template <bool kOffset, bool kBias>
static inline void q_epilogue_act(const QPanelOut& o) {
  switch (o.act) {
    case Activation::kNone:
      return q_epilogue_rows<kOffset, kBias, Activation::kNone>(o);
    case Activation::kRelu:
      return q_epilogue_rows<kOffset, kBias, Activation::kRelu>(o);
    case Activation::kGeluTanh:
      return q_epilogue_rows<kOffset, kBias, Activation::kGeluTanh>(o);
    case Activation::kSilu:
      return q_epilogue_rows<kOffset, kBias, Activation::kSilu>(o);
  }
  q_epilogue_rows<kOffset, kBias, Activation::kNone>(o);  // no other value: as before, no activation
}

// In the ISA's compilation rather than the driver's baseline one: with SSE2's 4-wide loops the epilogue was
// a tenth of an M = 17 GEMM whose weights stream from DRAM (no prefetch is issued while it runs), measured
// on the AMD EPYC of bench/README.
static inline void q_epilogue_impl(const QPanelOut& o) {
  if (o.col_sum != nullptr) {
    return o.bias != nullptr ? q_epilogue_act<true, true>(o) : q_epilogue_act<true, false>(o);
  }
  return o.bias != nullptr ? q_epilogue_act<false, true>(o) : q_epilogue_act<false, false>(o);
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

// One task's share of an attention call, as its phases see it. Each phase is a function of its own
// (noinline): as one inlined function the register allocation of every loop shifted with any edit
// elsewhere in it, and unchanged loops ran 3–5 % slower or faster (the softmax's exponentials when
// only the transposition changed).
namespace {  // compiled once per ISA file, with its flags: one definition per file
struct AttentionPart {
  const AttentionJob* j;
  int g;       ///< KV head
  int r0, r1;  ///< the part's rows of the group (query heads × queries, head-major)
  int nk;      ///< attended keys, their indices in keys[0..nk)
  const int* keys;
  int nkp;  ///< the score rows' stride
  int nkb;  ///< keys the score blocks cover (a multiple of kAttnKtBlock)
  const float* kt;
  float* scores;
  const float* q_row(int r) const {
    const int h = g * j->group + r / j->shape->num_queries, i = r % j->shape->num_queries;
    return j->q + static_cast<std::size_t>(i) * j->shape->ldq + h * j->shape->head_dim;
  }
  float* out_row(int r) const {
    const int h = g * j->group + r / j->shape->num_queries, i = r % j->shape->num_queries;
    return j->out + static_cast<std::size_t>(i) * j->shape->ldo + h * j->shape->head_dim;
  }
};
}  // namespace

// K of the attended keys transposed into blocks of 32 keys ([nkb / 32][dh][32]); the last block's
// slots past nk hold zeros (the score loop reads them, so they must be finite). The last block is
// zeroed whole with vector stores before its keys are written: one scalar store per slot, 128 bytes
// apart, was a fifth of GR00T's 17-key self-attention.
__attribute__((noinline)) static void attention_build_kt(const AttentionJob& j, int g, const int* keys, int nk, int nkb,
                                                         float* __restrict built) {
  const AttentionShape& s = *j.shape;
  const int dh = s.head_dim;
  constexpr int kB = kAttnKtBlock;
  const std::size_t block = static_cast<std::size_t>(dh) * kB;
  if (nk < nkb) {
    float* __restrict last = built + static_cast<std::size_t>(nkb / kB - 1) * block;
    for (std::size_t i = 0; i < block; i += 16) store16(last + i, splat16(0.0f));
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
}

// Scores: per block of 32 keys, rows four at a time where the registers hold them (AVX-512: 8
// accumulators), then in pairs (named accumulators: GCC keeps arrays of vectors in memory).
__attribute__((noinline)) static void attention_scores(const AttentionPart& a) {
  const int dh = a.j->shape->head_dim, nkp = a.nkp, r0 = a.r0, r1 = a.r1;
  constexpr int kB = kAttnKtBlock;
  const std::size_t block = static_cast<std::size_t>(dh) * kB;
  float* __restrict scores = a.scores;
  const float* __restrict kt = a.kt;
  for (int t0 = 0; t0 < a.nkb; t0 += kB) {
    int r = r0;
    for (; kQuadRows && r + 4 <= r1; r += 4) {
      const float* __restrict qa = a.q_row(r);
      const float* __restrict qb = a.q_row(r + 1);
      const float* __restrict qc = a.q_row(r + 2);
      const float* __restrict qe = a.q_row(r + 3);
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
      const float* __restrict qa = a.q_row(r);
      const float* __restrict qb = a.q_row(r + 1);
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
      const float* __restrict qa = a.q_row(r);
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
}

// kRows rows' scores → probabilities in place, their steps interleaved. Each row ends in latency chains
// (the maximum's and the sum's reductions, the division) and the rows are independent: one row at a time,
// the softmax was 22–35 % of GR00T's attention calls on the AMD EPYC of bench/README. Four at a time, a
// whole call (17 queries, 32 heads, 1 thread) took 41 → 36 µs at 17 keys, 83 → 75 at 46, 130 → 121 at 76
// and 188 → 177 at 122. Each row gets the same operations in the same order as alone.
// The maximum and the sum lane-wise over blocks of 16 keys, then across the lanes in a fixed order: one
// scalar chain of vmaxss / vaddss per row was a third of GR00T's cross-attention (122 keys). The maximum
// is exact in any order; the sum's order is fixed here, the same on every ISA. The scale, the
// exponentials and the normalisation run over whole vectors up to the next 16 keys: the score loop wrote
// every slot of its 32-key blocks, and what the slots past nk hold is never used (their scalar tails were
// a third of the softmax at GR00T's 46 and 76 keys).
template <int kRows>
static inline void attention_softmax_rows(float* const* s, int nk, float scale) {
  constexpr float kNegInf = -std::numeric_limits<float>::infinity();
  const int nk16 = nk / 16 * 16, nk16up = (nk + 15) / 16 * 16;
  Vec16 vmx[kRows];
  unroll<kRows>([&](auto i) { vmx[i] = splat16(kNegInf); });
  for (int t = 0; t < nk16up; t += 16) {
    unroll<kRows>([&](auto i) {
      Vec16 v = load16(s[i] + t);
      v *= scale;
      store16(s[i] + t, v);
      max_valid16(vmx[i], v, nk - t);
    });
  }
  float mx[kRows];
  unroll<kRows>([&](auto i) { mx[i] = max16(vmx[i]); });
  for (int t = 0; t < nk16up; t += 16) {
    unroll<kRows>([&](auto i) {
      float* __restrict p = s[i] + t;
      for (int l = 0; l < 16; ++l) p[l] = exp_approx(p[l] - mx[i]);
    });
  }
  Vec16 vsum[kRows];
  unroll<kRows>([&](auto i) { vsum[i] = Vec16{}; });
  for (int t = 0; t < nk16; t += 16) {
    unroll<kRows>([&](auto i) { vsum[i] += load16(s[i] + t); });
  }
  float sum[kRows];
  unroll<kRows>([&](auto i) { sum[i] = sum16_pairwise(vsum[i]); });
  for (int t = nk16; t < nk; ++t) {
    unroll<kRows>([&](auto i) { sum[i] += s[i][t]; });
  }
  float inv[kRows];
  unroll<kRows>([&](auto i) { inv[i] = 1.0f / sum[i]; });
  for (int t = 0; t < nk16up; t += 16) {
    unroll<kRows>([&](auto i) {
      float* __restrict p = s[i] + t;
      for (int l = 0; l < 16; ++l) p[l] *= inv[i];
    });
  }
}

// Each row's scores → probabilities in place: four rows at a time on AVX-512, then one (with AVX2, four or
// two at a time measured 2–5 % slower than one; NEON is untimed and takes one).
__attribute__((noinline)) static void attention_softmax(const AttentionPart& a) {
  const int nk = a.nk, nkp = a.nkp, rows = a.r1 - a.r0;
  const bool given = a.j->kt != nullptr;
  // A row, with the caller's K: its attended keys' scores gathered in order (keys[t] >= t) just before its
  // softmax, while it is in L1.
  auto row = [&](int r) {
    float* __restrict si = a.scores + static_cast<std::size_t>(r) * nkp;
    if (given) {
      for (int t = 0; t < nk; ++t) si[t] = si[a.keys[t]];
    }
    return si;
  };
  const float scale = a.j->scale;
  int r = 0;
  for (; kQuadRows && r + 4 <= rows; r += 4) {
    float* const s[4] = {row(r), row(r + 1), row(r + 2), row(r + 3)};
    attention_softmax_rows<4>(s, nk, scale);
  }
  for (; r < rows; ++r) {
    float* const s[1] = {row(r)};
    attention_softmax_rows<1>(s, nk, scale);
  }
}

// An output accumulator at the first block of keys starts from +0 (the same bits as zeroing the output
// first and loading it: the same first add), later ones from what the block before stored.
static inline Vec16 attention_acc(const float* o, bool first) { return first ? splat16(0.0f) : load16(o); }

// kRows rows' outputs over keys [t0, t1), columns d0 to d0 + 16·kBlocks (1–4 blocks of 16):
// kRows·kBlocks independent accumulators, each V vector loaded once for the rows. GR00T's head_dim 48
// in one pass: 32 columns and then 16 left the last pass of four rows four add chains, and the odd row
// (GR00T's 17 queries) one chain per pass, a quarter of the weighting at 122 keys, bound by the add's
// latency.
template <int kRows, int kBlocks>
static inline void attention_pv_rows(const float* const* p, float* const* o, int d0, const float* __restrict vg,
                                     const int* keys, std::size_t ldv, int t0, int t1) {
  const bool first = t0 == 0;
  Vec16 acc[kRows][kBlocks];
  unroll<kRows>(
      [&](auto i) { unroll<kBlocks>([&](auto b) { acc[i][b] = attention_acc(o[i] + d0 + 16 * b, first); }); });
  for (int t = t0; t < t1; ++t) {
    const float* vt = vg + static_cast<std::size_t>(keys[t]) * ldv + d0;
    Vec16 v[kBlocks];
    unroll<kBlocks>([&](auto b) { v[b] = load16(vt + 16 * b); });
    unroll<kRows>([&](auto i) {
      const float pt = p[i][t];
      unroll<kBlocks>([&](auto b) { acc[i][b] += pt * v[b]; });
    });
  }
  unroll<kRows>([&](auto i) { unroll<kBlocks>([&](auto b) { store16(o[i] + d0 + 16 * b, acc[i][b]); }); });
}

// Every column of kRows rows over keys [t0, t1): passes of 64 columns, one of the 16-column blocks left,
// then single columns.
template <int kRows>
static inline void attention_pv_all_columns(const float* const* p, float* const* o, int dh, const float* __restrict vg,
                                            const int* keys, std::size_t ldv, int t0, int t1) {
  int d0 = 0;
  for (; d0 + 64 <= dh; d0 += 64) attention_pv_rows<kRows, 4>(p, o, d0, vg, keys, ldv, t0, t1);
  switch ((dh - d0) / 16) {
    case 3:
      attention_pv_rows<kRows, 3>(p, o, d0, vg, keys, ldv, t0, t1);
      break;
    case 2:
      attention_pv_rows<kRows, 2>(p, o, d0, vg, keys, ldv, t0, t1);
      break;
    case 1:
      attention_pv_rows<kRows, 1>(p, o, d0, vg, keys, ldv, t0, t1);
      break;
    default:
      break;
  }
  for (d0 += (dh - d0) / 16 * 16; d0 < dh; ++d0) {
    for (int i = 0; i < kRows; ++i) {
      float acc = t0 == 0 ? 0.0f : o[i][d0];
      for (int t = t0; t < t1; ++t) acc += p[i][t] * vg[static_cast<std::size_t>(keys[t]) * ldv + d0];
      o[i][d0] = acc;
    }
  }
}

// out[d] = Σ_t p[t]·v[key t][d] per block of 64 keys (its V stays in cache for every row): rows four at a
// time in passes of up to 64 columns (AVX-512), else two at a time in 32 then 16; the odd row in passes
// of up to 64; then single columns.
__attribute__((noinline)) static void attention_pv(const AttentionPart& a) {
  const AttentionShape& s = *a.j->shape;
  const int dh = s.head_dim, nk = a.nk, nkp = a.nkp, r0 = a.r0, r1 = a.r1;
  const int* keys = a.keys;
  const float* __restrict scores = a.scores;
  const float* __restrict vg = a.j->v + a.g * dh;  // the group's values: column g · dh of every key row
  const std::size_t ldv = static_cast<std::size_t>(s.ldv);
  constexpr int kVB = 64;
  for (int t0 = 0; t0 < nk; t0 += kVB) {
    const int t1 = t0 + kVB < nk ? t0 + kVB : nk;
    const bool first = t0 == 0;
    int r = r0;
    for (; kQuadRows && r + 4 <= r1; r += 4) {
      const float* p[4];
      float* o[4];
      for (int i = 0; i < 4; ++i) {
        p[i] = scores + static_cast<std::size_t>(r + i - r0) * nkp;
        o[i] = a.out_row(r + i);
      }
      attention_pv_all_columns<4>(p, o, dh, vg, keys, ldv, t0, t1);
    }
    for (; r + 2 <= r1; r += 2) {
      const float* __restrict pa = scores + static_cast<std::size_t>(r - r0) * nkp;
      const float* __restrict pb = pa + nkp;
      float* __restrict oa = a.out_row(r);
      float* __restrict ob = a.out_row(r + 1);
      int d0 = 0;
      for (; d0 + 32 <= dh; d0 += 32) {
        Vec16 a0 = attention_acc(oa + d0, first), a1 = attention_acc(oa + d0 + 16, first);
        Vec16 b0 = attention_acc(ob + d0, first), b1 = attention_acc(ob + d0 + 16, first);
        for (int t = t0; t < t1; ++t) {
          const float* vt = vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0;
          const Vec16 v0 = load16(vt);
          const Vec16 v1 = load16(vt + 16);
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
        Vec16 a0 = attention_acc(oa + d0, first), b0 = attention_acc(ob + d0, first);
        for (int t = t0; t < t1; ++t) {
          const Vec16 v0 = load16(vg + static_cast<std::size_t>(keys[t]) * s.ldv + d0);
          a0 += pa[t] * v0;
          b0 += pb[t] * v0;
        }
        store16(oa + d0, a0);
        store16(ob + d0, b0);
      }
      for (; d0 < dh; ++d0) {
        float a0 = first ? 0.0f : oa[d0], b0 = first ? 0.0f : ob[d0];
        for (int t = t0; t < t1; ++t) {
          const float v = vg[static_cast<std::size_t>(keys[t]) * s.ldv + d0];
          a0 += pa[t] * v;
          b0 += pb[t] * v;
        }
        oa[d0] = a0;
        ob[d0] = b0;
      }
    }
    for (; r < r1; ++r) {
      const float* p[1] = {scores + static_cast<std::size_t>(r - r0) * nkp};
      float* o[1] = {a.out_row(r)};
      attention_pv_all_columns<1>(p, o, dh, vg, keys, ldv, t0, t1);
    }
  }
}

static inline void attention_head_impl(const AttentionJob& j, int task, int thread) {
  const AttentionShape& s = *j.shape;
  AttentionPart a{};
  a.j = &j;
  a.g = task / j.parts;
  const int part = task % j.parts, rows = j.group * s.num_queries;
  a.r0 = rows * part / j.parts;
  a.r1 = rows * (part + 1) / j.parts;
  int keys[kMaxAttentionKeys];
  int nk = 0;
  for (int t = 0; t < s.num_keys; ++t) {
    if (j.mask == nullptr || j.mask[t] != 0) keys[nk++] = t;
  }
  a.nk = nk;
  a.keys = keys;
  a.nkp = (s.num_keys + kAttnKeyBlock - 1) / kAttnKeyBlock * kAttnKeyBlock;  // the scratch's stride
  constexpr int kB = kAttnKtBlock;
  // K transposed in blocks of 32 keys, each block [dh][32] contiguous (the score loop reads it in order):
  // the caller's (every key, masked ones too: their scores are computed and dropped), or built here over
  // the attended keys only.
  const bool given = j.kt != nullptr;
  a.nkb = ((given ? s.num_keys : nk) + kB - 1) / kB * kB;
  a.scores = j.scratch + j.scratch_stride * static_cast<std::size_t>(thread);
  if (nk == 0) {  // every key masked: defined as zeros
    for (int r = a.r0; r < a.r1; ++r) {
      float* __restrict o = a.out_row(r);
      for (int d = 0; d < s.head_dim; ++d) o[d] = 0;
    }
    return;
  }
  const std::size_t block = static_cast<std::size_t>(s.head_dim) * kB;  // floats per block of keys
  if (given) {
    a.kt = j.kt + static_cast<std::size_t>(a.g) * j.kt_blocks * block;
  } else {
    float* built = a.scores + static_cast<std::size_t>(a.r1 - a.r0) * a.nkp;  // [nkb / 32][dh][32]
    attention_build_kt(j, a.g, keys, nk, a.nkb, built);
    a.kt = built;
  }
  attention_scores(a);
  attention_softmax(a);
  attention_pv(a);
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
