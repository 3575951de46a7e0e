// The one error type of pointact: a code and a fixed-size message, no heap. Every fallible call returns
// one, so a caller on the control thread can fail, explain why and still allocate nothing; start-up
// code prints message() and exits non-zero (DESIGN.md §7).
#pragma once

#include <cstddef>
#include <cstdint>

namespace pointact {

enum class StatusCode : std::uint8_t {
  kOk = 0,
  kInvalidArgument,  ///< the caller passed something outside the contract (a range, a shape, a NaN)
  kNotFound,         ///< a file, tensor, key or topic that should exist does not
  kIoError,          ///< reading or writing a file or device failed
  kFormat,           ///< a file or message does not follow its format (malformed, truncated)
  kUnavailable,      ///< a resource (DDS, a thread, the camera) could not be had
  kInternal,         ///< pointact itself broke a promise: a bug
};

const char* to_string(StatusCode code);

class [[nodiscard]] Status {
 public:
  static constexpr std::size_t kMessageCapacity = 512;

  Status() = default;  ///< ok
  static Status ok() { return {}; }
  /// printf-style message, truncated to kMessageCapacity − 1 characters.
  static Status error(StatusCode code, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

  bool is_ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  /// "" when ok.
  const char* message() const { return message_; }
  /// Prefixes the message with context ("model x.safetensors: " + message), keeping the code.
  Status& prefix(const char* fmt, ...) __attribute__((format(printf, 2, 3)));

 private:
  StatusCode code_ = StatusCode::kOk;
  char message_[kMessageCapacity] = {};
};

}  // namespace pointact

/// Returns the status of `expr` from the enclosing function when it is not ok.
#define POINTACT_RETURN_IF_ERROR(expr)                      \
  do {                                                      \
    ::pointact::Status pointact_status_ = (expr);           \
    if (!pointact_status_.is_ok()) return pointact_status_; \
  } while (false)
