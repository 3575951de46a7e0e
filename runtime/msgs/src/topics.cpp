#include <algorithm>
#include <cstring>

#include "pointact/msgs/msgs.h"

namespace pointact::msgs {

std::uint32_t set_text(std::uint8_t* field, std::size_t capacity, const char* text) {
  const std::size_t n = std::min(std::strlen(text), capacity);
  std::memcpy(field, text, n);  // NOLINT(bugprone-not-null-terminated-result): wire text is counted, not terminated
  if (n < capacity) std::memset(field + n, 0, capacity - n);
  return static_cast<std::uint32_t>(n);
}

}  // namespace pointact::msgs
