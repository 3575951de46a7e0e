// What the head's loader reports while it reads a checkpoint for conversion: every tensor in the form a
// device model stores it, each quantised linear's error, and progress per block. The converter
// (models/convert) implements it; loading on the robot passes none.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pointact/models/safetensors.h"

namespace pointact::models {

struct TensorRecorder {
  virtual ~TensorRecorder() = default;
  /// A tensor of the device model: `bytes` bytes at `data` (copy them: they are gone after the call).
  virtual void tensor(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape, const void* data,
                      std::size_t bytes) = 0;
  /// A linear quantised to int8: relative Frobenius error of its weights.
  virtual void quantised(const std::string& prefix, double relative_error) = 0;
  /// Block `index` (0-based) of `count` is loaded.
  virtual void block_loaded(int index, int count) = 0;
};

}  // namespace pointact::models
