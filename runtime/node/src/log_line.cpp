#include "log_line.h"

#include <unistd.h>

#include <cstdarg>
#include <cstdio>

namespace pointact::node {

void log_line(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  int n = std::vsnprintf(buf, sizeof buf - 1, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if (n > static_cast<int>(sizeof buf) - 2) n = static_cast<int>(sizeof buf) - 2;
  buf[n++] = '\n';
  const ssize_t w = ::write(2, buf, static_cast<std::size_t>(n));
  (void)w;
}

}  // namespace pointact::node
