// Internal: exp and the activations built on it, in plain float arithmetic that the compiler can
// vectorise. Only +, ×, / and exact bit operations, so every ISA computes identical results. Internal
// linkage (static): ISA files compile these with their own flags, and one out-of-line copy picked by the
// linker for all of them would run AVX-512 code on a machine without it.
#pragma once

#include <cstdint>
#include <cstring>

namespace pointact::kernels::internal {

/// e^x for x in float range; relative error < 2e-7 on [-87, 88], clamped outside.
static inline float exp_approx(float x) {
  x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
  const float log2e = 1.44269504088896341f;
  // n = round(x·log2e) via the 1.5·2²³ trick (exact for |x·log2e| < 2²²).
  const float shifter = 12582912.0f;
  const float t = x * log2e + shifter;
  const float n = t - shifter;
  // r = x − n·ln2 in two parts (Cody–Waite), |r| ≤ ln2/2.
  const float r = (x - n * 0.693145751953125f) - n * 1.428606765330187045e-06f;
  // Degree-6 Taylor polynomial of e^r on [-ln2/2, ln2/2].
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  // Unsigned (the same bits): a NaN input must not make the integer steps overflow, which would be
  // undefined (the softmax also exponentiates slots it never uses).
  std::uint32_t ni;
  std::memcpy(&ni, &t, sizeof ni);
  ni = (ni - 0x4B400000u) << 23;  // n as an integer, moved into the exponent field
  std::uint32_t pi;
  std::memcpy(&pi, &p, sizeof pi);
  pi += ni;
  float out;
  std::memcpy(&out, &pi, sizeof out);
  return out;
}

// GELU and SiLU are both x / (1 + e^t). Their exponents t and the quotient as functions of their own, for
// loops that take the exponentials in one pass and divide in another (the same operations either way).

/// −2u, u = √(2/π)·(x + 0.044715·x³).
static inline float gelu_tanh_exponent(float x) {
  const float u = 0.7978845608028654f * (x + 0.044715f * x * x * x);
  return -2.0f * u;
}
static inline float silu_exponent(float x) { return -x; }
/// x / (1 + e), e = e^t.
static inline float over_one_plus(float x, float e) { return x / (1.0f + e); }

/// GELU, tanh form: 0.5·x·(1 + tanh(u)) = x / (1 + e^(−2u)), u = √(2/π)·(x + 0.044715·x³).
static inline float gelu_tanh_approx(float x) { return over_one_plus(x, exp_approx(gelu_tanh_exponent(x))); }

static inline float silu_approx(float x) { return over_one_plus(x, exp_approx(silu_exponent(x))); }

}  // namespace pointact::kernels::internal
