// fp32 linear layers, y = act(x · wᵀ + bias), with weights packed at load time. Used by the fp32 head and
// for the layers that keep fp32 weights.
#pragma once

#include <cstddef>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/qgemm.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::kernels {

PackLayout sgemm_layout(Isa isa);

struct PackedSWeights {
  Isa isa = Isa::kScalar;
  int n = 0, k = 0, n_padded = 0;
  PackLayout layout;
  const float* data = nullptr;  ///< [n_padded / nr][k][nr]
  const float* bias = nullptr;  ///< [n] or nullptr
};

std::size_t packed_sweights_bytes(Isa isa, int n, int k);
PackedSWeights pack_sweights(Isa isa, const float* w, const float* bias, int n, int k, void* buffer);

/// y[m][ldy] = act(x[m][ldx] · wᵀ + bias).
/// Returns false (writing nothing) when w was packed for an ISA this build lacks.
bool sgemm(const float* x, int m, int ldx, const PackedSWeights& w, float* y, int ldy, Activation act,
           ThreadPool* pool);

}  // namespace pointact::kernels
