// The element-wise kernels compiled for the architecture's baseline (scalar x86-64 / NEON on aarch64).
#include "elementwise_impl.h"

namespace pointact::kernels::internal {
namespace {
void activate_portable(Activation act, float* x, std::size_t n) { activate_impl(act, x, n); }
void q_epilogue_portable(const QPanelOut& out) { q_epilogue_impl(out); }
void attention_head_portable(void* ctx, int h, int thread) {
  attention_head_impl(*static_cast<const AttentionJob*>(ctx), h, thread);
}
}  // namespace
extern const ElementwiseKernel kElementwisePortable = {activate_portable, attention_head_portable, q_epilogue_portable};
}  // namespace pointact::kernels::internal
