#include "pointact/core/status.h"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace pointact {

const char* to_string(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid argument";
    case StatusCode::kNotFound:
      return "not found";
    case StatusCode::kIoError:
      return "I/O error";
    case StatusCode::kFormat:
      return "format error";
    case StatusCode::kUnavailable:
      return "unavailable";
    case StatusCode::kInternal:
      return "internal error";
  }
  return "unknown";
}

Status Status::error(StatusCode code, const char* fmt, ...) {
  Status s;
  // An error never reads as ok, whatever the caller passed.
  s.code_ = code == StatusCode::kOk ? StatusCode::kInternal : code;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(s.message_, sizeof s.message_, fmt, ap);
  va_end(ap);
  return s;
}

Status& Status::prefix(const char* fmt, ...) {
  char head[kMessageCapacity];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(head, sizeof head, fmt, ap);
  va_end(ap);
  if (n <= 0) return *this;
  // Head first, then as much of the old message as still fits.
  char joined[kMessageCapacity];
  const std::size_t head_len = std::min(static_cast<std::size_t>(n), sizeof joined - 1);
  std::memcpy(joined, head, head_len);
  const std::size_t rest = std::min(std::strlen(message_), sizeof joined - 1 - head_len);
  std::memcpy(joined + head_len, message_, rest);
  joined[head_len + rest] = '\0';
  std::memcpy(message_, joined, sizeof message_);
  return *this;
}

}  // namespace pointact
