// The element-wise kernels compiled for the architecture's baseline (scalar x86-64 / NEON on aarch64).
#include "elementwise_impl.h"

namespace pointact::kernels::internal {
namespace {
void activate_portable(Activation act, float* x, std::size_t n) { activate_impl(act, x, n); }
void q_epilogue_portable(const QPanelOut& out) { q_epilogue_impl(out); }
void layer_norm_portable(const float* x, int m, int n, int ldx, const float* gamma, const float* beta, float eps,
                         float* y, int ldy) {
  layer_norm_impl(x, m, n, ldx, gamma, beta, eps, y, ldy);
}
void rms_norm_portable(const float* x, int m, int n, int ldx, float eps, float* y, int ldy) {
  rms_norm_impl(x, m, n, ldx, eps, y, ldy);
}
void attention_head_portable(void* ctx, int h, int thread) {
  attention_head_impl(*static_cast<const AttentionJob*>(ctx), h, thread);
}
}  // namespace
extern const ElementwiseKernel kElementwisePortable = {activate_portable, attention_head_portable, q_epilogue_portable,
                                                       layer_norm_portable, rms_norm_portable};
}  // namespace pointact::kernels::internal
