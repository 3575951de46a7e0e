// The element-wise kernels compiled with AVX2 flags (same source as every path: elementwise_impl.h).
#include "common/elementwise_impl.h"

namespace pointact::kernels::internal {
extern const ElementwiseKernel kElementwiseAvx2 = kElementwiseThisFile;
}  // namespace pointact::kernels::internal
