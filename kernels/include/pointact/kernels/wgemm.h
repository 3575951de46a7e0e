// Int8 weight-only linear layers with fp32 activations: y = (x · wᵀ) ⊙ scale + bias. For small M (the AdaLN
// regressions, one row per Euler step) this streams one byte per weight, so it runs near memory bandwidth.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::kernels {

/// Layout [n_padded / nr][k][nr] (kr = 1).
PackLayout wgemm_layout(Isa isa);

struct PackedWWeights {
  Isa isa = Isa::kScalar;
  int n = 0, k = 0, n_padded = 0;
  PackLayout layout;
  const std::int8_t* data = nullptr;
  const float* scale = nullptr;  ///< [n]
  const float* bias = nullptr;   ///< [n] or nullptr
};

std::size_t packed_wweights_bytes(Isa isa, int n, int k);
PackedWWeights pack_wweights(Isa isa, const std::int8_t* w, const float* scale, const float* bias, int n, int k,
                             void* buffer);

/// y[m][ldy] = act(x[m][ldx] · wᵀ ⊙ scale + bias), fp32 accumulation.
/// Returns false (writing nothing) when w was packed for an ISA this build lacks.
bool wgemm(const float* x, int m, int ldx, const PackedWWeights& w, float* y, int ldy, Activation act,
           ThreadPool* pool);

}  // namespace pointact::kernels
