// The one strict command-line number parser of pointact's tools: the whole value must be a number in the
// stated range ("--domain abc" is an error naming the option, never 0). parse_* return a Status; the
// *_arg forms print "TOOL: message (see --help)" and exit with status 2, for a tool's option loop.
#pragma once

#include <string>

#include "pointact/core/status.h"

namespace pointact::core {

Status parse_int(const char* option, const std::string& text, long long lo, long long hi, long long* out);
Status parse_number(const char* option, const std::string& text, double lo, double hi, double* out);

long long int_arg(const char* tool, const char* option, const std::string& text, long long lo, long long hi);
double number_arg(const char* tool, const char* option, const std::string& text, double lo, double hi);

}  // namespace pointact::core
