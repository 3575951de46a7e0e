// Where pointact-bench's reports go: the JSON to --json (or stdout), the markdown to --markdown (and
// always to stderr, for the person watching).
#pragma once

#include <string>

#include "commands.h"

namespace pointact::bench {

/// False (with a message naming `command` and the path) when a file cannot be written.
bool write_reports(const char* command, const Options& o, const std::string& json, const std::string& markdown);

}  // namespace pointact::bench
