// The element-wise kernels compiled for the architecture's baseline (scalar x86-64 / NEON on aarch64).
#include "elementwise_impl.h"

namespace pointact::kernels::internal {
extern const ElementwiseKernel kElementwisePortable = kElementwiseThisFile;
}  // namespace pointact::kernels::internal
