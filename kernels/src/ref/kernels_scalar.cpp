// Scalar micro-kernels: the reference every SIMD path must reproduce (int8: exactly) and the fallback
// on any CPU.
#include <cstdint>

#include "common/ukernels.h"

namespace pointact::kernels::internal {
namespace {

constexpr int kQNr = 8, kQKr = 4, kQMr = 4;
constexpr int kFNr = 8, kFMr = 4;

void qtile_scalar(const std::int8_t* a, int lda, int m, const std::int8_t* w, int k_steps, std::int32_t* acc, int ldacc,
                  bool accumulate, const std::int8_t* /*pf*/, const std::int8_t* /*pf_end*/) {
  for (int r = 0; r < m; ++r) {
    std::int32_t sums[kQNr] = {};
    const std::int8_t* ar = a + static_cast<std::size_t>(r) * lda;
    for (int s = 0; s < k_steps; ++s) {
      const std::int8_t* ws = w + static_cast<std::size_t>(s) * kQNr * kQKr;
      for (int c = 0; c < kQNr; ++c) {
        for (int i = 0; i < kQKr; ++i) sums[c] += ar[s * kQKr + i] * ws[c * kQKr + i];
      }
    }
    std::int32_t* out = acc + static_cast<std::size_t>(r) * ldacc;
    for (int c = 0; c < kQNr; ++c) out[c] = accumulate ? out[c] + sums[c] : sums[c];
  }
}

void quantize_scalar(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale) {
  quantize_rows_portable(x, m, k, ldx, data, k_padded, scale, false);
}

void wtile_scalar(const float* x, int ldx, int m, const std::int8_t* w, int k_count, float* acc, int ldacc,
                  bool accumulate) {
  for (int r = 0; r < m; ++r) {
    float sums[kFNr] = {};
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    for (int kk = 0; kk < k_count; ++kk) {
      for (int c = 0; c < kFNr; ++c) sums[c] += xr[kk] * static_cast<float>(w[kk * kFNr + c]);
    }
    float* out = acc + static_cast<std::size_t>(r) * ldacc;
    for (int c = 0; c < kFNr; ++c) out[c] = accumulate ? out[c] + sums[c] : sums[c];
  }
}

void stile_scalar(const float* x, int ldx, int m, const float* w, int k_count, float* acc, int ldacc, bool accumulate) {
  for (int r = 0; r < m; ++r) {
    float sums[kFNr] = {};
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    for (int kk = 0; kk < k_count; ++kk) {
      for (int c = 0; c < kFNr; ++c) sums[c] += xr[kk] * w[kk * kFNr + c];
    }
    float* out = acc + static_cast<std::size_t>(r) * ldacc;
    for (int c = 0; c < kFNr; ++c) out[c] = accumulate ? out[c] + sums[c] : sums[c];
  }
}

}  // namespace

extern const QKernel kQKernelScalar = {
    kQMr, {kQNr, kQKr}, false, qtile_scalar, quantize_scalar, row_abs_max_portable, quantize_slice_portable_s8};
extern const WKernel kWKernelScalar = {kFMr, {kFNr, 1}, wtile_scalar};
extern const SKernel kSKernelScalar = {kFMr, {kFNr, 1}, stile_scalar};

}  // namespace pointact::kernels::internal
