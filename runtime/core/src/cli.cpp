#include "pointact/core/cli.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace pointact::core {

Status parse_int(const char* option, const std::string& text, long long lo, long long hi, long long* out) {
  errno = 0;
  char* end = nullptr;
  // strtoll skips leading white space; a value is the number alone.
  const bool bare = !text.empty() && std::isspace(static_cast<unsigned char>(text[0])) == 0;
  const long long v = bare ? std::strtoll(text.c_str(), &end, 10) : 0;
  if (!bare || end == nullptr || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
    return Status::error(StatusCode::kInvalidArgument, "%s: expected an integer in [%lld, %lld], found '%s'", option,
                         lo, hi, text.c_str());
  }
  *out = v;
  return Status::ok();
}

Status parse_number(const char* option, const std::string& text, double lo, double hi, double* out) {
  errno = 0;
  char* end = nullptr;
  const bool bare = !text.empty() && std::isspace(static_cast<unsigned char>(text[0])) == 0;
  const double v = bare ? std::strtod(text.c_str(), &end) : 0.0;
  if (!bare || end == nullptr || *end != '\0' || errno == ERANGE || !std::isfinite(v) || v < lo || v > hi) {
    return Status::error(StatusCode::kInvalidArgument, "%s: expected a number in [%g, %g], found '%s'", option, lo, hi,
                         text.c_str());
  }
  *out = v;
  return Status::ok();
}

long long int_arg(const char* tool, const char* option, const std::string& text, long long lo, long long hi) {
  long long v = 0;
  const Status st = parse_int(option, text, lo, hi, &v);
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s (see --help)\n", tool, st.message());
    std::exit(2);
  }
  return v;
}

double number_arg(const char* tool, const char* option, const std::string& text, double lo, double hi) {
  double v = 0;
  const Status st = parse_number(option, text, lo, hi, &v);
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s (see --help)\n", tool, st.message());
    std::exit(2);
  }
  return v;
}

}  // namespace pointact::core
