// Int8 linear layers, W8A8: weights symmetric per output channel, activations quantised dynamically per
// row, exact int32 accumulation, fp32 scale/bias epilogue with an optional fused activation.
// Weights are packed once at load time into the chosen ISA's layout; calls allocate nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/isa.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::kernels {

enum class Activation : std::uint8_t { kNone = 0, kRelu, kGeluTanh, kSilu };

/// Panel layout of packed weights: [n_padded / nr][k_padded / kr][nr][kr], zero padded.
struct PackLayout {
  int nr = 1;  ///< output channels per panel
  int kr = 1;  ///< consecutive k per channel inside a panel step
};

/// The layout each ISA's int8 GEMM micro-kernel reads.
PackLayout qgemm_layout(Isa isa);

struct PackedQWeights {
  Isa isa = Isa::kScalar;
  int n = 0, k = 0;  ///< logical [out, in]
  int n_padded = 0, k_padded = 0;
  PackLayout layout;
  const std::int8_t* data = nullptr;
  const std::int32_t* col_sum = nullptr;  ///< Σ_k w[n, k] per channel (u8-activation compensation)
  const float* scale = nullptr;           ///< [n] dequantisation scale per output channel
  const float* bias = nullptr;            ///< [n] or nullptr
};

/// Bytes of the buffer pack_qweights() fills (64-byte aligned sections).
std::size_t packed_qweights_bytes(Isa isa, int n, int k);

/// Packs canonical row-major int8 weights w[n][k] (values in [-127, 127]) with their scales and optional
/// bias into `buffer` (64-byte aligned, packed_qweights_bytes() long). Pure function of its inputs.
PackedQWeights pack_qweights(Isa isa, const std::int8_t* w, const float* scale, const float* bias, int n, int k,
                             void* buffer);

/// Quantised activation rows. On VNNI paths the bytes hold q + 128 (unsigned), elsewhere q (signed).
struct QActivations {
  std::int8_t* data = nullptr;  ///< [m][k_padded]
  float* scale = nullptr;       ///< [m]: x ≈ q · scale
  int m = 0, k = 0, k_padded = 0;
  bool offset_u8 = false;
};

/// Bytes of workspace that qlinear()/quantize_rows() need for `m` rows of width `k` (any ISA), and
/// the int32 partial-sum scratch per thread.
std::size_t qactivations_bytes(int m, int k);
std::size_t qgemm_scratch_bytes(int m, int num_threads);

/// k rounded up to what every int8 layout needs.
int qgemm_k_padded(int k);

/// x[m][ldx] → QActivations in `buffer`: scale = max|x_row| / 127, q = round-to-nearest-even(x / scale).
/// All-zero rows get scale 0. Non-finite inputs propagate (the caller checks inputs before running).
QActivations quantize_rows(Isa isa, const float* x, int m, int k, int ldx, void* buffer);

/// y[m][ldy] = act((a · wᵀ) ⊙ (a.scale ⊗ w.scale) + bias). `scratch`: qgemm_scratch_bytes(m, threads).
/// Bit-identical across ISAs (exact int32 sums, the same fp32 epilogue order). Returns false, writing
/// nothing, when `a` does not fit `w` (other k, or quantised for another ISA's activation format).
bool qgemm(const QActivations& a, const PackedQWeights& w, float* y, int ldy, Activation act, void* scratch,
           ThreadPool* pool);

/// The raw int32 accumulators c[m][ldc] = Σ_k q_a[m, k] · w[n, k] (signed, compensation applied).
bool qgemm_s32(const QActivations& a, const PackedQWeights& w, std::int32_t* c, int ldc, void* scratch,
               ThreadPool* pool);

/// quantize_rows + qgemm. `workspace`: qactivations_bytes(m, k) + qgemm_scratch_bytes(m, threads). On a
/// pool, when every thread has panels to compute, each quantises its share of the rows inside the GEMM's
/// job (else the calling thread quantises first); the same bytes either way.
bool qlinear(const float* x, int m, int ldx, const PackedQWeights& w, float* y, int ldy, Activation act,
             void* workspace, ThreadPool* pool);
std::size_t qlinear_workspace_bytes(int m, int k, int num_threads);

/// The rows the last successful qlinear() on `workspace` quantised (m rows of width k, for `isa`): they stay
/// at the workspace's start, so further linears of the same input can run qgemm() on them with the
/// scratch after them (workspace + qactivations_bytes(m, k)) instead of quantising again.
QActivations qlinear_input(Isa isa, int m, int k, void* workspace);

/// The feed-forward pair y = w2 · act(w1 · x) (h = act(w1 · x) is written too): the bytes of qlinear(w1) then
/// qlinear(w2). On a pool where both GEMMs give every thread panels, it runs as one job in which each thread
/// quantises and multiplies by w2 only the hidden units its w1 panels wrote (w2 split along k, exact int32
/// partial sums), so h never crosses between cores. `workspace`: qffn_workspace_bytes(). False, writing
/// nothing, when the weights do not chain (w2.k ≠ w1.n, other ISAs).
bool qffn(const float* x, int m, int ldx, const PackedQWeights& w1, Activation act, const PackedQWeights& w2, float* h,
          int ldh, float* y, int ldy, void* workspace, ThreadPool* pool);
std::size_t qffn_workspace_bytes(Isa isa, int m, int k, int hidden, int n, int num_threads);
/// Whether qffn() runs as one job on `threads` threads (both GEMMs give every thread panels), else as two
/// qlinear() calls.
bool qffn_fuses(const PackedQWeights& w1, const PackedQWeights& w2, int threads);

}  // namespace pointact::kernels
