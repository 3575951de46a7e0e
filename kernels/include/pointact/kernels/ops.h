// Element-wise and normalisation ops of the DiT head, plus fp32 <-> bf16/f16 conversion. Each has a
// plain fp64 reference twin in ops_ref.h that the tests compare against.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/qgemm.h"

namespace pointact::kernels {

/// y = (x − mean) / sqrt(var + eps) · gamma + beta per row of n; gamma/beta nullptr = no affine.
/// `isa` picks the compilation (every ISA gives the same bits; an ISA this CPU lacks runs the portable one).
void layer_norm(const float* x, int m, int n, int ldx, const float* gamma, const float* beta, float eps, float* y,
                int ldy, Isa isa = Isa::kScalar);
/// y = x / sqrt(mean(x²) + eps) per row of n (Gemma's RMSNorm before its scale; π0.5's adaRMS modulates it).
void rms_norm(const float* x, int m, int n, int ldx, float eps, float* y, int ldy, Isa isa = Isa::kScalar);
/// x[r][c] = x[r][c] · (1 + scale[c]) + shift[c], in place (AdaLN modulate; one cond per sample).
void adaln_modulate(float* x, int m, int n, int ldx, const float* scale, const float* shift);
void gelu_tanh(float* x, std::size_t n);  ///< 0.5x(1 + tanh(√(2/π)(x + 0.044715x³))), in place
void silu(float* x, std::size_t n);       ///< x · sigmoid(x), in place
void relu(float* x, std::size_t n);
void apply_activation(Activation act, float* x, std::size_t n);
/// Numerically stable softmax of each row of n, in place.
void softmax(float* x, int m, int n, int ldx);
/// y += x (residual add), element-wise.
void add_inplace(float* y, const float* x, std::size_t n);
/// y += gate ⊙ x per row (gated residual; gate has n entries).
void add_gated_inplace(float* y, int m, int n, int ldy, const float* x, int ldx, const float* gate);

/// bf16 (the upper 16 bits of an fp32) and IEEE half conversion; fp32 → bf16/f16 round to nearest even.
void bf16_to_f32(const std::uint16_t* src, float* dst, std::size_t n);
void f32_to_bf16(const float* src, std::uint16_t* dst, std::size_t n);
void f16_to_f32(const std::uint16_t* src, float* dst, std::size_t n);
void f32_to_f16(const float* src, std::uint16_t* dst, std::size_t n);

}  // namespace pointact::kernels
