// The parity tool's inputs file (pointact-convert run), read for either head: every tensor checked
// against the model's shapes before use (a file made for another horizon or width is refused with the
// tensor named), and the displacement, given directly or as the target and gripper points.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "pointact/models/safetensors.h"

namespace pointact::tools {

struct RunInputs {
  const models::SafetensorsFile* file = nullptr;
  std::string path;  ///< for messages
  bool ok = true;    ///< false once a tensor was missing or of the wrong dtype or shape

  /// The tensor, of one of `dtypes` and exactly `shape`; else prints why, clears ok and returns nullptr.
  const models::TensorView* need(const char* name, std::initializer_list<models::DType> dtypes,
                                 const std::vector<std::int64_t>& shape);
  /// d = p_t − p_g from `displacement` [3] or `target_point` and `gripper_point` [3] (F32, metres, base
  /// frame); false when the file has neither (or, after clearing ok, a malformed one).
  bool displacement(float d[3]);
};

}  // namespace pointact::tools
