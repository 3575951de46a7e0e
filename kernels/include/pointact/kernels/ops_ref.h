// Plain reference twins of every kernel op, in fp64 (int64 for the integer GEMM), written for clarity
// rather than speed. Tests hold each ISA path against these.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/kernels/qgemm.h"

namespace pointact::kernels::ref {

/// c[m][n] = Σ_k a[m][k] · w[n][k] over signed int8 (row-major, canonical [out, in] weights).
void gemm_s8s8s32(const std::int8_t* a, const std::int8_t* w, int m, int n, int k, std::int64_t* c);
/// y[m][n] = Σ_k x[m][k] · w[n][k] + bias[n] in fp64.
void linear(const double* x, const double* w, const double* bias, int m, int n, int k, double* y);
void activation(Activation act, double* x, std::size_t n);
void layer_norm(const double* x, int m, int n, const double* gamma, const double* beta, double eps, double* y);
void rms_norm(const double* x, int m, int n, double eps, double* y);
void softmax(double* x, int m, int n);
/// Multi-head attention on contiguous [rows][heads · head_dim] arrays.
void attention(const double* q, const double* k, const double* v, const std::uint8_t* key_mask, int nq, int nk,
               int heads, int head_dim, double scale, double* out);

}  // namespace pointact::kernels::ref
