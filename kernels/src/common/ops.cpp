#include "pointact/kernels/ops.h"

#include <cmath>
#include <cstring>

#include "math_approx.h"
#include "ukernels.h"

namespace pointact::kernels {

namespace {
// The norms in the ISA's own compilation; an ISA this CPU lacks gets the portable one (the same bits).
const internal::ElementwiseKernel* norm_kernel(Isa isa) {
  static const IsaSupport support = detect_isa_support();
  return internal::ekernel(support.has(isa) ? isa : Isa::kScalar);
}
}  // namespace

void layer_norm(const float* x, int m, int n, int ldx, const float* gamma, const float* beta, float eps, float* y,
                int ldy, Isa isa) {
  norm_kernel(isa)->layer_norm(x, m, n, ldx, gamma, beta, eps, y, ldy);
}

void rms_norm(const float* x, int m, int n, int ldx, float eps, float* y, int ldy, Isa isa) {
  norm_kernel(isa)->rms_norm(x, m, n, ldx, eps, y, ldy);
}

void adaln_modulate(float* x, int m, int n, int ldx, const float* scale, const float* shift) {
  for (int r = 0; r < m; ++r) {
    float* xr = x + static_cast<std::size_t>(r) * ldx;
    for (int c = 0; c < n; ++c) xr[c] = xr[c] * (1.0f + scale[c]) + shift[c];
  }
}

void gelu_tanh(float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = internal::gelu_tanh_approx(x[i]);
}

void silu(float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = internal::silu_approx(x[i]);
}

void relu(float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = x[i] > 0.0f ? x[i] : 0.0f;
}

void apply_activation(Activation act, float* x, std::size_t n) {
  switch (act) {
    case Activation::kNone:
      return;
    case Activation::kRelu:
      relu(x, n);
      return;
    case Activation::kGeluTanh:
      gelu_tanh(x, n);
      return;
    case Activation::kSilu:
      silu(x, n);
      return;
  }
}

void softmax(float* x, int m, int n, int ldx) {
  for (int r = 0; r < m; ++r) {
    float* xr = x + static_cast<std::size_t>(r) * ldx;
    float mx = xr[0];
    for (int c = 1; c < n; ++c) mx = xr[c] > mx ? xr[c] : mx;
    float sum = 0;
    for (int c = 0; c < n; ++c) {
      xr[c] = internal::exp_approx(xr[c] - mx);
      sum += xr[c];
    }
    const float inv = 1.0f / sum;
    for (int c = 0; c < n; ++c) xr[c] *= inv;
  }
}

void add_inplace(float* y, const float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) y[i] += x[i];
}

void add_gated_inplace(float* y, int m, int n, int ldy, const float* x, int ldx, const float* gate) {
  for (int r = 0; r < m; ++r) {
    float* yr = y + static_cast<std::size_t>(r) * ldy;
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    for (int c = 0; c < n; ++c) yr[c] += gate[c] * xr[c];
  }
}

void bf16_to_f32(const std::uint16_t* src, float* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t bits = static_cast<std::uint32_t>(src[i]) << 16;
    std::memcpy(&dst[i], &bits, sizeof bits);
  }
}

void f32_to_bf16(const float* src, std::uint16_t* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, &src[i], sizeof bits);
    if ((bits & 0x7F800000u) == 0x7F800000u && (bits & 0x007FFFFFu) != 0) {
      dst[i] = static_cast<std::uint16_t>((bits >> 16) | 0x0040u);  // keep NaN a (quiet) NaN
      continue;
    }
    const std::uint32_t rounding = 0x7FFFu + ((bits >> 16) & 1u);  // round to nearest, ties to even
    dst[i] = static_cast<std::uint16_t>((bits + rounding) >> 16);
  }
}

void f16_to_f32(const std::uint16_t* src, float* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t h = src[i];
    const std::uint32_t sign = (h & 0x8000u) << 16;
    const std::uint32_t exp = (h >> 10) & 0x1Fu;
    std::uint32_t mant = h & 0x3FFu;
    std::uint32_t bits;
    if (exp == 0x1F) {
      bits = sign | 0x7F800000u | (mant << 13);
    } else if (exp != 0) {
      bits = sign | ((exp + 112) << 23) | (mant << 13);
    } else if (mant == 0) {
      bits = sign;
    } else {  // subnormal half: normalise
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while ((mant & 0x400u) == 0);
      bits = sign | (static_cast<std::uint32_t>(112 - e) << 23) | ((mant & 0x3FFu) << 13);
    }
    std::memcpy(&dst[i], &bits, sizeof bits);
  }
}

void f32_to_f16(const float* src, std::uint16_t* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, &src[i], sizeof bits);
    const std::uint32_t sign = (bits >> 16) & 0x8000u;
    const std::uint32_t abs = bits & 0x7FFFFFFFu;
    std::uint16_t h;
    if (abs >= 0x7F800000u) {
      h = static_cast<std::uint16_t>(sign | 0x7C00u | (abs > 0x7F800000u ? 0x200u : 0u));
    } else if (abs >= 0x477FF000u) {  // rounds to ≥ 65520: overflow to infinity
      h = static_cast<std::uint16_t>(sign | 0x7C00u);
    } else if (abs >= 0x38800000u) {  // normal half
      const std::uint32_t rounded = abs + 0xFFFu + ((abs >> 13) & 1u);
      h = static_cast<std::uint16_t>(sign | ((rounded - 0x38000000u) >> 13));
    } else if (abs >= 0x33000000u) {  // subnormal half, round to nearest even
      const std::uint32_t e = abs >> 23;
      const std::uint32_t mant = (abs & 0x7FFFFFu) | 0x800000u;
      const std::uint32_t shift = 126 - e;  // 14..24
      const std::uint32_t halfway = 1u << (shift - 1);
      std::uint32_t q = mant >> shift;
      const std::uint32_t rem = mant & ((1u << shift) - 1);
      if (rem > halfway || (rem == halfway && (q & 1u))) ++q;
      h = static_cast<std::uint16_t>(sign | q);
    } else {
      h = static_cast<std::uint16_t>(sign);
    }
    dst[i] = h;
  }
}

}  // namespace pointact::kernels
