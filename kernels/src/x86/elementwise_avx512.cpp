// The element-wise kernels compiled with AVX512 flags (same source as every path: elementwise_impl.h).
#include "common/elementwise_impl.h"

namespace pointact::kernels::internal {
namespace {
void activate_avx512(Activation act, float* x, std::size_t n) { activate_impl(act, x, n); }
void q_epilogue_avx512(const QPanelOut& out) { q_epilogue_impl(out); }
void layer_norm_avx512(const float* x, int m, int n, int ldx, const float* gamma, const float* beta, float eps,
                       float* y, int ldy) {
  layer_norm_impl(x, m, n, ldx, gamma, beta, eps, y, ldy);
}
void rms_norm_avx512(const float* x, int m, int n, int ldx, float eps, float* y, int ldy) {
  rms_norm_impl(x, m, n, ldx, eps, y, ldy);
}
void attention_head_avx512(void* ctx, int h, int thread) {
  attention_head_impl(*static_cast<const AttentionJob*>(ctx), h, thread);
}
}  // namespace
extern const ElementwiseKernel kElementwiseAvx512 = {activate_avx512, attention_head_avx512, q_epilogue_avx512,
                                                     layer_norm_avx512, rms_norm_avx512};
}  // namespace pointact::kernels::internal
