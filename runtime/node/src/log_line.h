// pointactd's log: one line to stderr per call, formatted into a stack buffer and written with write(2),
// so the control thread can log a transition without allocating.
#pragma once

namespace pointact::node {

void log_line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace pointact::node
