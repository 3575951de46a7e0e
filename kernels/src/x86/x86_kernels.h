// Internal: x86-64 micro-kernels shared between the per-ISA kernel tables.
#pragma once

#include <cstdint>

namespace pointact::kernels::internal {

/// AVX2 activation quantiser; writes q + 128 when offset_u8 (VNNI's u8 × s8 operands).
void quantize_avx2_s8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale);
void quantize_avx2_u8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale);
/// AVX-512 (F, BW, VL) quantiser, u8 = q + 128 only (the AVX-512 VNNI kernel's operand); same bits.
void quantize_avx512_u8(const float* x, int m, int k, int ldx, std::int8_t* data, int k_padded, float* scale);
/// The same two steps apart, for a quantisation split by columns (RowAbsMaxFn, QuantizeSliceFn).
void row_abs_max_avx2(const float* x, int m, int k, int ldx, float* amax);
void quantize_slice_avx2_s8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq);
void quantize_slice_avx2_u8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq);
void row_abs_max_avx512(const float* x, int m, int k, int ldx, float* amax);
void quantize_slice_avx512_u8(const float* x, int m, int k, int ldx, const float* amax, std::int8_t* data, int ldq);

}  // namespace pointact::kernels::internal
