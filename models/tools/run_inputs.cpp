#include "run_inputs.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace pointact::tools {

const models::TensorView* RunInputs::need(const char* name, std::initializer_list<models::DType> dtypes,
                                          const std::vector<std::int64_t>& shape) {
  const models::TensorView* t = file->find(name);
  const bool dtype_ok = t != nullptr && std::find(dtypes.begin(), dtypes.end(), t->dtype) != dtypes.end();
  if (dtype_ok && t->shape == shape) return t;
  models::TensorView want;
  want.dtype = *dtypes.begin();
  want.shape = shape;
  std::fprintf(stderr, "%s: tensor '%s' must be %s%s, found %s\n", path.c_str(), name, want.describe().c_str(),
               dtypes.size() > 1 ? " (or BF16, F16)" : "", t == nullptr ? "nothing" : t->describe().c_str());
  ok = false;
  return nullptr;
}

bool RunInputs::displacement(float d[3]) {
  if (file->find("displacement") != nullptr) {
    const models::TensorView* dv = need("displacement", {models::DType::kF32}, {3});
    if (dv != nullptr) std::memcpy(d, dv->data, 3 * sizeof(float));
    return dv != nullptr;
  }
  if (file->find("target_point") == nullptr && file->find("gripper_point") == nullptr) return false;
  const models::TensorView* pt = need("target_point", {models::DType::kF32}, {3});
  const models::TensorView* pg = need("gripper_point", {models::DType::kF32}, {3});
  if (pt == nullptr || pg == nullptr) return false;
  // d = p_t − p_g, the method's only spatial input (method.md §1.3).
  for (int i = 0; i < 3; ++i) d[i] = static_cast<const float*>(pt->data)[i] - static_cast<const float*>(pg->data)[i];
  return true;
}

}  // namespace pointact::tools
